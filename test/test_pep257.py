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
"""Docstring lint (PEP 257), as ament_python packages have it: ament_pep257 where importable.

ament_pep257 has no PyPI wheel; on the PyPI install path ruff's pydocstyle rules (D) with the
pep257 convention, the repository's configuration (pyproject.toml), check the same thing: the
docstring findings (D codes) of ``ruff check`` with that configuration.
"""

import importlib.util
from pathlib import Path
import re
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[1]


def test_pep257():
    if importlib.util.find_spec('ament_pep257') is not None:
        from ament_pep257.main import main

        rc = main(argv=[str(ROOT / 'monowheel_sim'), str(ROOT / 'launch'), str(ROOT / 'test')])
        assert rc == 0, 'Found code style errors / warnings'
        return
    # Not --select D: on the command line that would also drop the configuration's ignores.
    result = subprocess.run(
        [sys.executable, '-m', 'ruff', 'check', '--no-cache', '--output-format', 'concise', '.'],
        cwd=ROOT, capture_output=True, text=True, check=False)
    docstring_errors = [line for line in result.stdout.splitlines()
                        if re.search(r':\d+:\d+: D\d{3} ', line)]
    assert not docstring_errors, 'pep257 (ruff D rules):\n' + '\n'.join(docstring_errors)
