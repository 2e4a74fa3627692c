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
"""The model as an input/output system for python-control: ``(t, x, u, params)`` functions.

For linearisation and control design with the Python Control Systems Library
(``pip install ".[control]"``; https://python-control.readthedocs.io)::

    import control
    from monowheel_sim.model import MonowheelParams, cruise
    from monowheel_sim.model.iosystem import nonlinear_system

    p = MonowheelParams()
    sys = nonlinear_system(p)
    c = cruise(p, 5.0)  # steady at 5 m/s
    lin = control.linearize(sys, [c.theta1, 0.0, 0.0, 5.0 / p.wheel_radius],
                            [c.engine_torque, 0.0])

* state x = (theta1, theta2, theta1_dot, theta2_dot) [rad, rad/s], the model's state with the
  tyre rolling (the model is built with ``ideal_rolling``: the rolling equations, whatever
  the friction; :func:`~monowheel_sim.model.simulate` follows slip and lift-off);
* input u = (Ce, Cb) [N m], the requested engine couple and brake couple (>= 0), which pass
  the vehicle's limits at the state as in the integrator (``apply_limits``);
* output y = (speed, frame_angle, engine_speed): R * theta2_dot [m/s], the frame's angle from
  hanging alpha + theta1 - pi/2 wrapped to (-pi, pi] [rad], and the engine speed relative to
  the frame [rad/s].

:func:`update` is ``dx/dt``: the rates and :meth:`MonowheelModel.accelerations
<monowheel_sim.model.MonowheelModel.accelerations>`, the same function the integrator
integrates, in the mode (stick or slip of the brake and of rolling resistance, the engine's
envelope) that holds at the state. The right-hand side is smooth only within a mode:
linearise where the mode does not change nearby, e.g. at a cruise (the wheel rolling, no
brake); at a standstill the rolling resistance sticks, and a linearisation there sees the
stuck wheel. python-control integrates with its own ODE solvers; the exact event-located RK4
of this package is :func:`~monowheel_sim.model.simulate`. This module imports python-control
only in :func:`nonlinear_system`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .dynamics import Variant
from .measures import frame_angle
from .monowheel import MonowheelModel
from .params import MonowheelParams

__all__ = ['INPUTS', 'OUTPUTS', 'STATES', 'nonlinear_system', 'output', 'update']

#: Names of the state, input and output signals (python-control's ``states``, ``inputs``,
#: ``outputs``).
STATES = ('theta1', 'theta2', 'theta1_dot', 'theta2_dot')
INPUTS = ('engine_torque', 'brake_torque')
OUTPUTS = ('speed', 'frame_angle', 'engine_speed')

Array = npt.NDArray[np.float64]


def _model(params: Mapping[str, Any] | None) -> MonowheelModel:
    model = None if params is None else params.get('model')
    if not isinstance(model, MonowheelModel):
        msg = "params: must hold the vehicle's MonowheelModel under 'model'"
        raise TypeError(msg)
    return model


def _couples(u: Sequence[float]) -> tuple[float, float]:
    ce, cb = float(u[0]), float(u[1])
    return ce, max(cb, 0.0)  # the brake's range starts at 0, as in simulate


def update(t: float, x: Sequence[float], u: Sequence[float],
           params: Mapping[str, Any] | None) -> Array:
    """Return dx/dt [rad/s, rad/s^2] at state ``x`` and input ``u`` (time-invariant).

    ``params['model']`` is the :class:`MonowheelModel`; ``params['apply_limits']`` (default
    true) passes the couples through the vehicle's limits.
    """
    model = _model(params)
    limits = True if params is None else bool(params.get('apply_limits', True))
    ce, cb = _couples(u)
    a1, a2 = model.accelerations(x, ce, cb, apply_limits=limits)
    return np.array([float(x[2]), float(x[3]), a1, a2])


def output(t: float, x: Sequence[float], u: Sequence[float],
           params: Mapping[str, Any] | None) -> Array:
    """Return y = (speed [m/s], frame angle from hanging [rad], engine speed [rad/s])."""
    model = _model(params)
    p = model.params
    psi = frame_angle(p.body_cog_angle, float(x[0]))
    return np.array([p.wheel_radius * float(x[3]), psi, model.engine_speed(x)])


def nonlinear_system(vehicle: MonowheelParams | MonowheelModel, variant: Variant = 'full', *,
                     apply_limits: bool = True, name: str = 'monowheel') -> Any:
    """Return a ``control.NonlinearIOSystem`` of the vehicle (needs python-control).

    ``vehicle`` is the parameters (with ``variant``) or a model (its parameters and variant),
    its tyre rolling (``ideal_rolling``). The system's ``params`` hold
    the model (``'model'``) and ``apply_limits``; python-control passes them to
    :func:`update` and :func:`output`.
    """
    try:
        import control
    except ImportError as exc:
        msg = ('python-control is not installed: pip install "monowheel_sim[control]" '
               '(or pip install control)')
        raise ImportError(msg) from exc
    if isinstance(vehicle, MonowheelModel):
        variant, vehicle = vehicle.variant, vehicle.params
    # The system's states are the rolling tyre's four: its tyre rolls whatever the forces.
    model = MonowheelModel(vehicle, variant, ideal_rolling=True)
    return control.nlsys(update, output, states=list(STATES), inputs=list(INPUTS),
                         outputs=list(OUTPUTS), name=name,
                         params={'model': model, 'apply_limits': apply_limits})
