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
"""The supervisor when the sim outpaces the controller: sim_node and controller_node processes.

One sim and one controller (defaults) in ``/rtf``. Each run pauses the sim, sets its initial
state and real_time_factor through its parameter service (what ``ros2 param set`` does), resets
it, and resumes; the test publishes the set-point at 20 Hz of wall time and records every
joint_states sample (kept serialized, so that the recording keeps up with the sim at factor 0).
The assertions are on the physics: the frame angle from hanging stays within max_frame_angle
(45 deg) in every sample received, the samples cover the run, and at factor 1 the manoeuvre is
done. Nothing here asserts on wall-clock timing.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
import math
import time

from geometry_msgs.msg import Twist
import pytest
from rclpy.parameter import Parameter
from ros_helpers import (
    TIMEOUT,
    NodeProcess,
    Probe,
    RawRecorder,
    diagnostics_values,
    domain_id_for,
    stamp_ns,
    wait_until,
)
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from monowheel_sim.config import render_parameter_file
from monowheel_sim.config.controller import ControllerOptions
from monowheel_sim.model import MonowheelParams, cruise, top_speed

DOMAIN = domain_id_for(__name__)
NS = '/rtf'
PARAMS = MonowheelParams()
R = PARAMS.wheel_radius
OPTIONS = ControllerOptions.from_mapping({})
LIMIT = OPTIONS.max_frame_angle
TOP = 0.98 * top_speed(PARAMS)
CONTROLLER = 'monowheel_sim.nodes.controller_node'
#: Largest gap [s of sim time] between two recorded samples for a run to count as covered. As
#: fast as possible the recorder (a Python process on a shared machine) loses samples; the
#: frame then coasts, and its swing (1.5 s period, amplitude kept but for the bearing damping)
#: repeats its peak in the samples it gets, and the sim's own overturn check sees every step.
#: (As fast as possible the samples received depend on the machine's load, a reader starved
#: for a second missing seconds of sim time: there the sim's own peak, ``Run.sim_peak``,
#: covers the run instead; lockstep, issue 13, will make the samples deterministic.)
MAX_SAMPLE_GAP = {1.0: 0.05, 10.0: 0.05}
#: Smallest share of the 100 Hz samples a run must have recorded (at factor 0 a starved
#: recorder got 39 % in one run on a loaded machine).
MIN_SAMPLE_SHARE = {1.0: 0.9, 10.0: 0.9}


@dataclass
class Loop:
    probe: Probe
    states: RawRecorder
    controller: NodeProcess


@dataclass
class Run:
    """Samples of one run: sim time [s] from the reset, frame angle theta1 [rad], speed [m/s].

    ``overturned``: a sim_node ``vehicle`` diagnostics of the run said so; ``sim_peak`` [rad]
    the largest |frame angle from hanging| the sim saw since the run's reset
    (``frame_angle_peak_rad``). The sim checks the frame at every publish step, so neither
    depends on the samples the test received.
    """

    t: list[float]
    theta1: list[float]
    speed: list[float]
    overturned: bool
    sim_peak: float

    @property
    def peak(self) -> float:
        return max(abs(x) for x in self.theta1)

    @property
    def largest_gap(self) -> float:
        return max(b - a for a, b in zip(self.t, self.t[1:], strict=False))


@pytest.fixture(scope='module')
def loop(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Loop]:
    log_dir = tmp_path_factory.mktemp('logs')
    params_file = tmp_path_factory.mktemp('config') / 'monowheel.yaml'
    params_file.write_text(render_parameter_file(), encoding='utf-8')
    probe = Probe(DOMAIN)
    sim = NodeProcess(DOMAIN, params_file, namespace=NS, log_dir=log_dir,
                      params={'publish_markers': False})
    ctl = NodeProcess(DOMAIN, namespace=NS, log_dir=log_dir, module=CONTROLLER)
    try:
        states = RawRecorder(probe, f'{NS}/joint_states', JointState)
        probe.subscribe_diagnostics(NS)
        probe.publish(f'{NS}/cmd_vel', Twist())
        probe.wait_for_subscriber(f'{NS}/cmd_vel')
        probe.wait_for(f'{NS}/diagnostics', lambda m: any(
            s.name.endswith(': control') and 'confirmed' in diagnostics_values(
                m, ': control')['vehicle'] for s in m.status))
        yield Loop(probe, states, ctl)
    finally:
        ctl_status = ctl.stop()
        sim_status = sim.stop()
        probe.close()
    assert ctl_status == 0, ctl.stderr
    assert sim_status == 0, sim.stderr
    assert 'Traceback' not in ctl.stderr


def controller_diagnostics(loop: Loop) -> dict[str, str]:
    """Return the latest controller diagnostics received (wait for one)."""
    probe = loop.probe
    probe.wait_for(f'{NS}/diagnostics', lambda m: any(
        s.name.endswith(': control') for s in m.status))
    latest = [m for m in probe.messages(f'{NS}/diagnostics')
              if any(s.name.endswith(': control') for s in m.status)]
    return diagnostics_values(latest[-1], ': control')


def fresh_diagnostics(loop: Loop) -> dict[str, str]:
    """Return controller diagnostics published after this call (one period, wall)."""
    loop.probe.clear(f'{NS}/diagnostics')
    return controller_diagnostics(loop)


def pause(loop: Loop, paused: bool) -> None:
    loop.probe.call(SetBool, f'{NS}/sim_node/pause', SetBool.Request(data=paused))


def set_sim(loop: Loop, **values: float) -> None:
    result = loop.probe.set_parameters(f'{NS}/sim_node', [
        Parameter(name, Parameter.Type.DOUBLE, value) for name, value in values.items()])
    assert all(r.successful for r in result), result


def publish_setpoint(loop: Loop, setpoint: float) -> None:
    twist = Twist()
    twist.linear.x = setpoint
    loop.probe.publish(f'{NS}/cmd_vel', twist)


def run(loop: Loop, rtf: float, speed: float, setpoint: float, duration: float, *,
        until: Callable[[JointState, float], bool] | None = None,
        switch: tuple[float, float] | None = None, timeout: float = 180.0) -> Run:
    """Run one manoeuvre and return its samples.

    Start at a steady cruise at ``speed`` [m/s] with real_time_factor ``rtf``, ask for
    ``setpoint`` [m/s] for ``duration`` s of sim time (or until ``until(last sample, t)``).
    ``switch`` = (t, factor): set real_time_factor to ``factor`` at sim time ``t`` [s].
    """
    c = cruise(PARAMS, speed)
    pause(loop, True)
    set_sim(loop, initial_theta1=c.theta1 if speed else 0.0, initial_theta2_dot=speed / R,
            real_time_factor=rtf)
    publish_setpoint(loop, setpoint)
    loop.probe.call(Trigger, f'{NS}/sim_node/reset', Trigger.Request())
    loop.states.clear()
    loop.probe.clear(f'{NS}/diagnostics')
    pause(loop, False)
    end = time.monotonic() + timeout
    t0: float | None = None
    try:
        while True:
            publish_setpoint(loop, setpoint)
            time.sleep(0.05)
            last = loop.states.last()
            if last is None:
                continue
            if t0 is None:
                t0 = stamp_ns(loop.states.messages()[0]) * 1e-9
            t = stamp_ns(last) * 1e-9 - t0
            if switch is not None and t >= switch[0]:
                set_sim(loop, real_time_factor=switch[1])
                switch = None
            if t >= duration or (until is not None and until(last, t)):
                break
            if time.monotonic() > end:
                msg = f'timed out: {t:.1f} of {duration} s of sim time'
                raise TimeoutError(msg)
    finally:
        pause(loop, True)
        set_sim(loop, real_time_factor=1.0)
    # The sim's vehicle diagnostics of the run, up to the first one published after it.
    during = len(vehicle_diagnostics(loop))
    wait_until(lambda: len(vehicle_diagnostics(loop)) > during, TIMEOUT,
               'sim_node vehicle diagnostics after the run')
    overturned = any(d['overturned'] == 'true' for d in vehicle_diagnostics(loop))
    sim_peak = float(vehicle_diagnostics(loop)[-1]['frame_angle_peak_rad'])
    msgs = loop.states.messages()
    assert t0 is not None
    return Run([stamp_ns(m) * 1e-9 - t0 for m in msgs], [m.position[0] for m in msgs],
               [R * m.velocity[1] for m in msgs], overturned, sim_peak)


def vehicle_diagnostics(loop: Loop) -> list[dict[str, str]]:
    """Return the sim_node ``vehicle`` diagnostics received since the last clear."""
    return [diagnostics_values(m, ': vehicle') for m in loop.probe.messages(f'{NS}/diagnostics')
            if any(s.name.endswith(': vehicle') for s in m.status)]


def stopped(last: JointState, t: float) -> bool:
    return t > 6.0 and abs(R * last.velocity[1]) < 0.05


def reversing(last: JointState, t: float) -> bool:
    return t > 6.0 and R * last.velocity[1] < -0.95 * OPTIONS.max_reverse_speed


#: (start speed, set-point, sim time [s], end condition at factor 1) of the worst steps.
STEPS = {
    'rest to max_speed': (0.0, OPTIONS.max_speed, 10.0, None),
    'top speed to 0': (TOP, 0.0, 40.0, stopped),
    'top speed to full reverse': (TOP, -OPTIONS.max_reverse_speed, 45.0, reversing),
}


@pytest.mark.parametrize('rtf', [1.0, 10.0, 0.0])
@pytest.mark.parametrize('step', list(STEPS))
def test_worst_steps_stay_within_max_frame_angle(loop: Loop, step: str, rtf: float) -> None:
    speed, setpoint, duration, done = STEPS[step]
    before = int(controller_diagnostics(loop)['outpaced_total'])
    if rtf == 0.0:
        duration = 30.0  # the controller coasts: 30 s of sim time is many frame swings
    got = run(loop, rtf, speed, setpoint, duration, until=done)
    print(f'{step} at real-time factor {rtf:g}: {len(got.t)} samples over {got.t[-1]:.1f} s, '
          f'largest gap {got.largest_gap:.3f} s, peak frame angle '
          f'{math.degrees(got.peak):.1f} deg, final speed {got.speed[-1]:.2f} m/s')
    assert got.t[-1] >= (duration if done is None else 6.0)
    if rtf in MAX_SAMPLE_GAP:
        assert got.largest_gap <= MAX_SAMPLE_GAP[rtf]
        assert len(got.t) >= MIN_SAMPLE_SHARE[rtf] * got.t[-1] / 0.01
    assert got.peak <= LIMIT, math.degrees(got.peak)
    # The sim saw every sample the test got (diagnostics carry 6 significant digits).
    assert got.peak <= got.sim_peak * (1.0 + 1e-5)
    assert got.sim_peak <= LIMIT, math.degrees(got.sim_peak)
    assert not got.overturned
    assert loop.controller.proc.poll() is None  # alive
    diag = fresh_diagnostics(loop)
    outpaced = int(diag['outpaced_total']) - before
    print(f'    controller: {outpaced} outpacings, mode at the end {diag["mode"]}')
    # The controller either kept up and did the manoeuvre, or it was outpaced and said so
    # (as fast as possible, a Python controller on 2 shared cores: the latter; at factor 1 a
    # starved controller too). It may have been coasting since the run before: then the count
    # stays and the mode says it.
    # Pulled away, or stopped / reversed.
    did_it = got.speed[-1] > 8.0 if done is None else done(loop.states.last(), got.t[-1])
    assert did_it or outpaced >= 1 or diag['mode'] == 'outpaced', (diag, got.speed[-1])


@pytest.mark.parametrize('rtf', [0.0, 25.0])
def test_issue_reproduction_at_rest(loop: Loop, rtf: float) -> None:
    # The issue: vehicle at rest, set-point 0, real_time_factor set to 0 (or 25) at run time.
    # Before: the frame reached 38, 145, 3774 deg and controller_node died.
    got = run(loop, 1.0, 0.0, 0.0, 40.0, switch=(1.0, rtf))
    assert got.t[-1] >= 40.0
    assert got.peak <= LIMIT, math.degrees(got.peak)
    assert not got.overturned
    assert loop.controller.proc.poll() is None


def test_switch_to_as_fast_as_possible_during_a_hard_stop(loop: Loop) -> None:
    # The sim is set to factor 0 while the controller brakes hard from top speed (the frame
    # tilted back): the controller releases the couples, and the released frame stays within
    # max_frame_angle because the supervisor kept the state coast-safe.
    got = run(loop, 1.0, TOP, 0.0, 30.0, switch=(1.5, 0.0))
    braking = [th for t, th in zip(got.t, got.theta1, strict=True) if 0.5 < t < 1.5]
    assert max(braking) > math.radians(15)  # it was braking hard when the switch came
    assert got.peak <= LIMIT, math.degrees(got.peak)
    assert not got.overturned
    assert loop.controller.proc.poll() is None
