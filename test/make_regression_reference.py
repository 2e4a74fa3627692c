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
"""Write test/data/regression_35259f7.json: the regression scenarios run on the old code.

Not a test. Run from the repository root with the model core of commit 35259f7 (before the
powertrain) first on the path::

    mkdir -p /tmp/before && git archive 35259f7 | tar -x -C /tmp/before
    PYTHONPATH=/tmp/before .venv/bin/python test/make_regression_reference.py

The drive scenario uses the couple 2.0 * 0.95 N m: the old drivetrain was lossless, so this is
what a 2 N m engine couple delivers through a drivetrain of efficiency 0.95 in forward drive.
"""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys

sys.path.insert(1, str(Path(__file__).resolve().parent))

from regression_scenarios import compute

import monowheel_sim
from monowheel_sim.model import MonowheelParams


def main() -> int:
    """Compute the scenarios on the importable model core and write the JSON file."""
    out = Path(__file__).resolve().parent / 'data' / 'regression_35259f7.json'
    data = compute(MonowheelParams(), 2.0 * 0.95)
    data['source'] = {
        'commit': '35259f7',
        'package': str(Path(monowheel_sim.__file__).parent),
        'command': 'PYTHONPATH=/tmp/before .venv/bin/python test/make_regression_reference.py',
        'python': sys.version.split()[0],
        'numpy': subprocess.run([sys.executable, '-c', 'import numpy; print(numpy.__version__)'],
                                capture_output=True, text=True, check=True).stdout.strip(),
    }
    out.parent.mkdir(exist_ok=True)
    text = json.dumps(data, sort_keys=True, separators=(',', ':'))
    out.write_text(text + '\n', encoding='utf-8')
    print(f'wrote {out}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
