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
"""Scenarios of the regression test, written once for the old and the new code.

``compute(params, drive_couple)`` uses only the API that the model core had before the
powertrain (commit 35259f7): ``test/make_regression_reference.py`` runs it on that code to write
``test/data/regression_35259f7.json``, and ``test/test_model_regression.py`` runs it on today's
code. Every number is kept as ``repr`` text, so a comparison can be exact.
"""

from __future__ import annotations

import dataclasses
from typing import Any

#: Steps between kept samples of a trajectory.
EVERY = 50
X0 = ((0.0, 0.0, 0.0, 0.0), (0.1, 0.0, 0.0, 1.0), (0.0, 0.0, 0.5, 0.0),
      (0.0, 0.0, 0.0, -1.0), (0.2, 1.0, 0.3, 0.3), (0.0, 0.0, 0.0, 2.0))


def _engine(t: float) -> float:
    return 2.0 if t < 0.8 else -1.0


def _brake(t: float) -> float:
    return 0.0 if t < 1.2 else 90.0


def _cli_engine(t: float) -> float:
    return 2.0 if t < 10.0 else (0.7 if t < 18.0 else 0.0)


def _cli_brake(t: float) -> float:
    return 120.0 if t >= 20.0 else 0.0


def _kept(states: Any) -> list[list[str]]:
    rows = list(range(0, len(states), EVERY))
    if rows[-1] != len(states) - 1:
        rows.append(len(states) - 1)
    return [[repr(float(v)) for v in states[k][:4]] for k in rows]


def compute(params: Any, drive_couple: float) -> dict[str, Any]:
    """Every result of the scenarios for vehicle ``params`` (see the module docstring).

    ``drive_couple`` [N m] is the engine couple of the ``drive`` scenario (3 s from 4 rad/s of
    wheel speed, forward drive throughout).
    """
    from monowheel_sim import model as m
    from monowheel_sim.model import analysis

    out: dict[str, Any] = {}
    for variant in ('full', 'paper'):
        for i, x0 in enumerate(X0):
            rho1 = (0.2, 0.35)[i // 3]
            s = (0.0, 0.009, 0.03)[i % 3]
            p = dataclasses.replace(params, body_cog_distance=rho1,
                                    rolling_resistance_length=s)
            run = m.simulate(m.MonowheelModel(p, variant), 3.0, engine_torque=_engine,
                             brake_torque=_brake, initial_state=x0)
            out[f'batch_{variant}_{i}'] = _kept(run.state)
        run = m.simulate(m.MonowheelModel(params, variant), 35.0, engine_torque=_cli_engine,
                         brake_torque=_cli_brake)
        out[f'cli_{variant}'] = _kept(run.state)
    run = m.simulate(m.MonowheelModel(params), 3.0, engine_torque=drive_couple,
                     initial_state=(0.0, 0.0, 0.0, 4.0))
    out['drive'] = _kept(run.state)
    cruises = {}
    for v in (0.0, 5.0, 10.0, 15.0, 20.0):
        c = m.cruise(params, v)
        cp = m.cruise(params, v, 'paper')
        cruises[repr(v)] = [repr(c.engine_torque), repr(c.theta1), repr(c.engine_power),
                            repr(c.engine_speed), repr(cp.engine_torque), repr(cp.theta1)]
    out['cruise'] = cruises
    limit = m.overturn_limit(params)
    friction = analysis.friction_limits(params)
    out['closed_forms'] = {
        'top_speed_full': repr(m.top_speed(params)),
        'top_speed_paper': repr(m.top_speed(params, 'paper')),
        'paper_eq24': repr(m.paper_min_cruise_torque(params)),
        'overturn': [repr(limit.wheel_couple), repr(limit.engine_torque), repr(limit.tilt),
                     repr(limit.textbook_couple)],
        'friction': [repr(friction.wheel_couple), repr(friction.engine_torque),
                     repr(friction.lift_off_rate)],
    }
    # (brake_loop_speed before the powertrain, brake_overturn_speed after it.)
    brake = getattr(analysis, 'brake_overturn_speed', None) or analysis.brake_loop_speed
    out['simulated_limits'] = {
        'step_past_horizontal': repr(analysis.step_overturn_limit(params, rounds=2)),
        'brake_past_horizontal': repr(brake(params, rounds=2)),
    }
    out['drive_couple'] = repr(drive_couple)
    return out
