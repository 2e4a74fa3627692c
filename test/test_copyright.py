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
"""Copyright and license notices, as ament_python packages have them: ament_copyright.

The package's license is Apache-2.0 (package.xml, setup.py, LICENSE). Every source file starts
with a copyright line and the standard Apache-2.0 notice that ament_copyright recognises (the
header of the ros2 repositories). Where ament_copyright is installed (a ROS install) it is run
and must pass; on the PyPI install path, which has no ament_copyright wheel, the same header is
checked here line by line, so a file without it fails either way.
"""

import importlib.util
from pathlib import Path
import re
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCE_DIRS = ('monowheel_sim', 'launch', 'test', 'scripts', 'bench')
COPYRIGHT = re.compile(r'# Copyright \d{4}(-\d{4})? \S.*')
#: The Apache-2.0 notice under the copyright line, as in the ros2 repositories.
NOTICE = """\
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
""".splitlines()


def source_files() -> list[Path]:
    files = [ROOT / 'setup.py']
    for folder in SOURCE_DIRS:
        files += sorted((ROOT / folder).rglob('*.py'))
    return files


def test_license_is_declared_once():
    license_ = ET.parse(ROOT / 'package.xml').getroot().findtext('license')
    assert license_ == 'Apache-2.0'
    assert "license='Apache-2.0'" in (ROOT / 'setup.py').read_text(encoding='utf-8')


def has_header(path: Path) -> bool:
    lines = path.read_text(encoding='utf-8').splitlines()
    if lines and lines[0].startswith('#!'):
        lines = lines[1:]
    return (len(lines) > len(NOTICE) and COPYRIGHT.fullmatch(lines[0]) is not None
            and lines[1:1 + len(NOTICE)] == NOTICE)


def test_every_source_file_has_the_header():
    missing = [str(p.relative_to(ROOT)) for p in source_files() if not has_header(p)]
    assert not missing, (f'{len(missing)} of {len(source_files())} source files lack the '
                         f'copyright + Apache-2.0 header (first: {missing[0]})')


def test_the_header_check_rejects_a_short_form(tmp_path):
    spdx = tmp_path / 'spdx.py'
    spdx.write_text('# Copyright 2026 someone\n# SPDX-License-Identifier: Apache-2.0\n')
    assert not has_header(spdx)
    full = tmp_path / 'full.py'
    full.write_text('\n'.join(['#!/usr/bin/env python3', '# Copyright 2026 someone', *NOTICE,
                               '"""Doc."""', '']))
    assert has_header(full)


def test_license_file_is_the_apache_2_text():
    text = (ROOT / 'LICENSE').read_text(encoding='utf-8')
    assert 'Apache License' in text and 'Version 2.0, January 2004' in text
    assert 'END OF TERMS AND CONDITIONS' in text


@pytest.mark.skipif(importlib.util.find_spec('ament_copyright') is None,
                    reason='ament_copyright is not installed (no PyPI wheel; a ROS install '
                    'has it): the same header is checked by test_every_source_file_has_the_header')
def test_ament_copyright():
    from ament_copyright.main import main

    assert main(argv=[str(ROOT / d) for d in SOURCE_DIRS if (ROOT / d).is_dir()]) == 0
