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
"""flake8 lint, as ament_python packages have it: ament_flake8 where it is importable.

``colcon test`` in a ROS install runs ament_flake8 (its default configuration: line length 99,
google import order, single quotes). ament_flake8 has no PyPI wheel, so on the PyPI install
path the same rules are checked by ruff with the repository's configuration (pyproject.toml:
pycodestyle E/W, pyflakes F, import order I in ament's style, quotes as ament_flake8 expects,
line length 99), which is also what ``scripts/test`` runs before pytest.
"""

import importlib.util
from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]


def test_flake8():
    if importlib.util.find_spec('ament_flake8') is not None:
        from ament_flake8.main import main_with_errors

        rc, errors = main_with_errors(argv=[str(ROOT)])
        assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)
        return
    result = subprocess.run([sys.executable, '-m', 'ruff', 'check', '--no-cache', '.'],
                            cwd=ROOT, capture_output=True, text=True, check=False)
    assert result.returncode == 0, f'ruff check (flake8 rules):\n{result.stdout}{result.stderr}'
