# Copyright 2026 monowheel_sim developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.
"""Give the venv install of monowheel_sim the layout of a colcon (ament_python) install.

    python scripts/_ament_layout.py PREFIX

``scripts/_common.sh`` (ensure_venv) runs it with the venv's interpreter after the editable
install, and on every later ensure_venv: it only changes what differs, so it is a quick no-op
when the layout is current, and it follows files added to or removed from setup.py's data
files without a reinstall. What it makes, as ``colcon build --symlink-install`` would:

* ``PREFIX/lib/monowheel_sim/<name>`` for every console script in setup.py: a relative symlink
  to ``PREFIX/bin/<name>``, which pip wrote. ``ros2 run`` looks there (ros2pkg walks
  ``lib/<package>`` of the package's ament prefix for executable files), and so does launch_ros's
  ``Node`` (``ExecutableInPackage``: ``which`` in ``lib/<package>``).
* ``PREFIX/<destination>/<name>`` for every file of setup.py's ``data_files`` (the ament index
  marker, package.xml, config, launch, urdf, rviz, foxglove): a symlink to the repository's
  file, one per file inside real directories, so that ``os.walk`` finds them (ros2launch
  walks the share directory for the launch file, and does not follow directory symlinks);
  edits in the repository take effect at once.

Anything else in ``PREFIX/lib/monowheel_sim`` and ``PREFIX/share/monowheel_sim`` goes (stale links,
the directory symlinks of the earlier venv layout). Exit status 0, or 1 with one line on stderr.
"""

from __future__ import annotations

import contextlib
from contextlib import chdir
import importlib
import os
from pathlib import Path
import runpy
import sys
from types import ModuleType
from typing import Any

PACKAGE = 'monowheel_sim'
ROOT = Path(__file__).resolve().parents[1]
#: Marks the temporary link of an atomic replacement: ``.<name>.<pid>.layout-tmp``.
_TMP_SUFFIX = '.layout-tmp'


class LayoutError(Exception):
    """The prefix cannot be given the layout (the message says why)."""


class _SetuptoolsStandIn(ModuleType):
    """``setuptools`` for reading setup.py: ``setup`` records its arguments, nothing is built.

    Quicker than importing setuptools (this runs on every ensure_venv, with ``python -I -S``);
    any other name setup.py imports comes from the real setuptools, imported only then (with
    the site-packages, if the interpreter was started without them).
    """

    def __init__(self) -> None:
        super().__init__('setuptools')
        self.arguments: dict[str, Any] = {}

    def setup(self, **kwargs: Any) -> None:
        self.arguments.update(kwargs)

    @staticmethod
    def find_packages(*_args: Any, **_kwargs: Any) -> list[str]:
        return []  # the packages are not part of the layout

    def __getattr__(self, name: str) -> Any:
        if name.startswith('__'):
            raise AttributeError(name)
        if sys.flags.no_site:
            import site
            site.main()
        stand_in = sys.modules.pop('setuptools')
        try:
            real = importlib.import_module('setuptools')
        finally:
            sys.modules['setuptools'] = stand_in
        return getattr(real, name)


def setup_arguments(root: Path = ROOT) -> dict[str, Any]:
    """Return the keyword arguments setup.py gives setuptools.setup (it is run, not installed)."""
    stand_in = _SetuptoolsStandIn()
    real = sys.modules.pop('setuptools', None)
    sys.modules['setuptools'] = stand_in
    try:
        with chdir(root):  # setup.py globs relative to the current directory, as pip runs it
            runpy.run_path(str(root / 'setup.py'), run_name='__main__')
    finally:
        del sys.modules['setuptools']
        if real is not None:
            sys.modules['setuptools'] = real
    return stand_in.arguments


def console_script_names(arguments: dict[str, Any]) -> list[str]:
    """Names of the console scripts (``name = module:function``) in setup.py's arguments."""
    entries = arguments.get('entry_points', {}).get('console_scripts', [])
    return sorted(entry.split('=', 1)[0].strip() for entry in entries)


def wanted_links(prefix: Path, root: Path = ROOT) -> dict[Path, str]:
    """Every link of the layout: its path in ``prefix`` -> the target it must point to."""
    arguments = setup_arguments(root)
    lib = prefix / 'lib' / PACKAGE
    links: dict[Path, str] = {}
    for name in console_script_names(arguments):
        script = prefix / 'bin' / name
        if not os.access(script, os.X_OK):
            msg = (f'console script {name} is missing from {prefix / "bin"} (the editable '
                   'install did not write it)')
            raise LayoutError(msg)
        links[lib / name] = os.path.relpath(script, lib)
    for destination, sources in arguments.get('data_files', []):
        for source in sources:
            path = root / source
            if not path.is_file():
                msg = f'setup.py data_files: {source} is not a file in {root}'
                raise LayoutError(msg)
            links[prefix / destination / path.name] = str(path)
    return links


def _owned_roots(prefix: Path) -> tuple[Path, Path]:
    """Return the folders of the prefix that belong to this package alone (pruned of others)."""
    return prefix / 'lib' / PACKAGE, prefix / 'share' / PACKAGE


def _real_directory(path: Path, prefix: Path) -> None:
    """Make ``path`` a real directory; a symlink on the way is replaced inside owned folders.

    Writing through a directory symlink of the earlier layout would put links into the
    repository itself, so such a symlink is removed first. Outside the owned folders (e.g. the
    ament index, shared with the ROS wheels) a symlink is an error instead.
    """
    owned = _owned_roots(prefix)
    current = prefix
    for part in path.relative_to(prefix).parts:
        current = current / part
        if current.is_symlink():
            if not any(current == o or current.is_relative_to(o) for o in owned):
                msg = f'{current} is a symlink; expected a directory of the prefix'
                raise LayoutError(msg)
            current.unlink(missing_ok=True)  # missing: a concurrent run was quicker
        current.mkdir(exist_ok=True)


def _link(path: Path, target: str) -> bool:
    """Make ``path`` a symlink to ``target``; True if it changed (replaced atomically)."""
    if path.is_symlink() and os.readlink(path) == target:
        return False
    if path.is_dir() and not path.is_symlink():
        msg = f'{path} is a directory; expected a link to {target}'
        raise LayoutError(msg)
    tmp = path.with_name(f'.{path.name}.{os.getpid()}{_TMP_SUFFIX}')
    tmp.unlink(missing_ok=True)
    os.symlink(target, tmp)
    os.replace(tmp, path)  # a concurrent reader sees the old entry or the new, never none
    return True


def _in_use_by_another_run(name: str) -> bool:
    """Whether ``name`` is the temporary link of a run (another process) still going on."""
    if not name.endswith(_TMP_SUFFIX):
        return False
    pid = name[:-len(_TMP_SUFFIX)].rpartition('.')[2]
    if not pid.isdigit() or int(pid) == os.getpid():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False  # left behind by a run that ended before replacing it
    except PermissionError:
        return True
    return True


def _prune(prefix: Path, keep: set[Path]) -> list[Path]:
    """Remove whatever the owned folders hold beyond ``keep``; return what was removed."""
    removed = []
    for root in _owned_roots(prefix):
        if not root.is_dir() or root.is_symlink():
            continue
        for folder, dirnames, filenames in os.walk(root, topdown=False):
            base = Path(folder)
            for name in filenames + [d for d in dirnames if (base / d).is_symlink()]:
                path = base / name
                if path not in keep and not _in_use_by_another_run(name):
                    path.unlink(missing_ok=True)
                    removed.append(path)
            if base != root and not any(base.iterdir()):
                with contextlib.suppress(FileNotFoundError):
                    base.rmdir()
                removed.append(base)
    return removed


def lay_out(prefix: Path, root: Path = ROOT) -> tuple[int, int]:
    """Bring ``prefix`` to the layout; return (links made or changed, entries removed)."""
    prefix = Path(os.path.abspath(prefix))
    links = wanted_links(prefix, root)
    for owned in _owned_roots(prefix):
        if owned.is_symlink():
            owned.unlink(missing_ok=True)
    changed = 0
    for path, target in sorted(links.items()):
        _real_directory(path.parent, prefix)
        changed += _link(path, target)
    removed = _prune(prefix, set(links))
    return changed, len(removed)


def main(argv: list[str] | None = None) -> int:
    """Command line: ``_ament_layout.py PREFIX``; prints a line only if it changed something."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print('usage: _ament_layout.py PREFIX', file=sys.stderr)
        return 2
    prefix = Path(args[0])
    if not (prefix / 'bin').is_dir():
        print(f'_ament_layout.py: {prefix} has no bin/ (not an install prefix)', file=sys.stderr)
        return 1
    try:
        changed, removed = lay_out(prefix)
    except (LayoutError, OSError) as exc:
        print(f'_ament_layout.py: {exc}', file=sys.stderr)
        return 1
    if changed or removed:
        print(f'ament layout of {prefix}: {changed} links made, {removed} stale entries removed',
              file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
