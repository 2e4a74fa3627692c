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
"""The notebooks of examples/ run from top to bottom, as "Run all" runs them.

The code cells are executed in order in one namespace, in a fresh interpreter with
matplotlib's Agg back end (no Jupyter kernel is needed for that). A notebook is kept without
outputs, so that a change to it reads as a change to its code.
"""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / 'examples').glob('*.ipynb'))

_RUN = '''
import json, sys
import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt
cells = json.load(open(sys.argv[1], encoding='utf-8'))['cells']
namespace = {'__name__': '__main__'}
for i, cell in enumerate(cells):
    if cell['cell_type'] == 'code':
        exec(compile(''.join(cell['source']), f'cell {i}', 'exec'), namespace)
figures = plt.get_fignums()
for n in figures:
    plt.figure(n).savefig(f'figure_{n}.png')
print(f'FIGURES {len(figures)}')
'''


def test_there_is_a_notebook() -> None:
    assert NOTEBOOKS


@pytest.mark.parametrize('notebook', NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_and_is_kept_without_outputs(notebook: Path, tmp_path: Path) -> None:
    doc = json.loads(notebook.read_text(encoding='utf-8'))
    assert doc['nbformat'] == 4
    code = [c for c in doc['cells'] if c['cell_type'] == 'code']
    assert code and all(c['outputs'] == [] and c['execution_count'] is None for c in code)
    done = subprocess.run([sys.executable, '-c', _RUN, str(notebook)], capture_output=True,
                          text=True, timeout=600, check=False, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout.split('FIGURES ')[-1]) >= 1
    assert all(p.stat().st_size > 10_000 for p in tmp_path.glob('figure_*.png'))


def test_a_policy_runs_the_same_in_the_environment_and_against_sim_node_in_lockstep() -> None:
    from ros_helpers import domain_id_for, ros_env

    done = subprocess.run([sys.executable, str(ROOT / 'examples' / 'lockstep_policy.py'),
                           '--periods', '300'], capture_output=True, text=True, timeout=300,
                          env=ros_env(domain_id_for(__name__)), cwd=ROOT, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    assert '300 periods (3 s)' in done.stdout
    assert 'largest state difference 0' in done.stdout and 'bit-identical' in done.stdout
