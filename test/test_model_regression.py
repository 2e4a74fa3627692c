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
"""The powertrain changes the default vehicle's results only where its parameters say so.

``test/data/regression_35259f7.json`` holds the results of ``test/regression_scenarios.py`` as
the model core computed them before the powertrain (commit 35259f7; written by
``test/make_regression_reference.py``): trajectories through stops and brake locks in both
variants, the offline tool's default profile, the cruise table, top speed, the saddle-node and
friction limits and the two simulated limits. Today's code must give them bit for bit when the
new parameters are neutral, and the default vehicle must differ from them exactly as its new
parameters (drivetrain efficiency, rev limiter) say.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from regression_scenarios import compute

from monowheel_sim.model import MonowheelParams

REFERENCE = json.loads((Path(__file__).parent / 'data' / 'regression_35259f7.json').read_text(
    encoding='utf-8'))
P = MonowheelParams()
ETA = P.drivetrain_efficiency
#: The new parameters with values that change nothing: no rev limiter, an ideal drivetrain
#: (the engine braking limits, the table and the drag height are neutral by default).
NEUTRAL = dataclasses.replace(P, max_engine_speed=1e9, drivetrain_efficiency=1.0)


@pytest.fixture(scope='module')
def neutral():
    return compute(NEUTRAL, float(REFERENCE['drive_couple']))


@pytest.fixture(scope='module')
def ideal_drivetrain():
    """Return the results of the default vehicle with a lossless drivetrain."""
    return compute(dataclasses.replace(P, drivetrain_efficiency=1.0),
                   float(REFERENCE['drive_couple']))


def _same(got, key):
    assert got[key] == REFERENCE[key], key


def test_reference_is_from_the_code_before_the_powertrain():
    assert REFERENCE['source']['commit'] == '35259f7'
    assert REFERENCE['drive_couple'] == repr(2.0 * 0.95)


@pytest.mark.parametrize('key', [k for k in REFERENCE if k not in ('source', 'drive_couple')])
def test_neutral_parameters_reproduce_the_old_results_bit_for_bit(neutral, key):
    _same(neutral, key)


@pytest.mark.parametrize('key', [k for k in REFERENCE if k.startswith(('batch_', 'cli_'))]
                         + ['simulated_limits', 'drive'])
def test_the_rev_limiter_changes_nothing_below_it(ideal_drivetrain, key):
    """The default rev limiter (9000 rpm) is never reached in these runs: identical results."""
    _same(ideal_drivetrain, key)


def test_top_speed_is_where_the_rev_limiter_says(ideal_drivetrain):
    old = float(REFERENCE['closed_forms']['top_speed_full'])
    new = float(ideal_drivetrain['closed_forms']['top_speed_full'])
    assert new == P.max_engine_speed * P.wheel_radius / P.engine_ratio < old
    assert float(ideal_drivetrain['closed_forms']['top_speed_paper']) == new


def test_drivetrain_efficiency_scales_exactly_what_it_should():
    """Efficiency eta divides the engine's couples by eta, and changes nothing else.

    The cruise couple and the engine's shares of the limits grow by 1 / eta; tilts, the wheel
    couples, the paper variant and a forward-drive run at eta * Ce do not change.
    """
    got = compute(P, 2.0)
    assert got['drive'] == REFERENCE['drive']  # 2 N m through eta = 1.9 N m, bit for bit
    for speed, row in REFERENCE['cruise'].items():
        new = got['cruise'][speed]
        assert float(new[0]) * ETA == pytest.approx(float(row[0]), rel=1e-15)  # Ce
        assert new[1] == row[1]  # frame tilt
        assert float(new[2]) * ETA == pytest.approx(float(row[2]), rel=1e-15)  # power
        assert new[3:] == row[3:]  # engine speed; the paper variant's couple and tilt
    old, new = REFERENCE['closed_forms'], got['closed_forms']
    assert new['paper_eq24'] == old['paper_eq24']
    assert new['overturn'][0] == old['overturn'][0] and new['overturn'][2:] == old['overturn'][2:]
    assert float(new['overturn'][1]) * ETA == pytest.approx(float(old['overturn'][1]), rel=1e-15)
    assert new['friction'][0] == old['friction'][0] and new['friction'][2] == old['friction'][2]
    assert float(new['friction'][1]) * ETA == pytest.approx(float(old['friction'][1]), rel=1e-15)
