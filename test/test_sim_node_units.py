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
"""The parts of sim_node that need no running ROS graph: options, stepper, messages, docs."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import pytest

from monowheel_sim.config import (
    SIM_NODE_OPTION_NAMES,
    SIM_NODE_OPTIONS,
    Option,
    VehicleOptions,
    WorldOptions,
    check_sim_node,
    load_parameter_file,
    render_parameter_file,
    vehicle_from_values,
)
from monowheel_sim.model import (
    PARAMETER_SPECS,
    MonowheelModel,
    MonowheelParams,
    ParameterError,
    simulate,
)
from monowheel_sim.nodes.messages import Frames, Sample, StateMessages, joint_efforts
from monowheel_sim.nodes.parameters import SIM_PARAMETERS
from monowheel_sim.tools.generate import INTERFACES_DOC, render_interfaces_doc
from monowheel_sim.world.stepper import CommandError, Stepper

MODEL = MonowheelModel(MonowheelParams())


# ---------------------------------------------------------------------- options


def test_defaults_are_valid() -> None:
    opts = check_sim_node({})
    assert opts.world.dt == 1e-3
    assert opts.world.steps_per(opts.vehicle.publish_rate_hz) == 10
    assert opts.vehicle.initial_state == (0.0, 0.0, 0.0, 0.0)
    assert WorldOptions() == opts.world and VehicleOptions() == opts.vehicle


@pytest.mark.parametrize(('values', 'message'), [
    ({'physics_rate_hz': 0.0}, r'physics_rate_hz: must be in \[100, 100000\] Hz, got 0.0'),
    ({'physics_rate_hz': 50.0}, r'physics_rate_hz: must be in \[100, 100000\] Hz, got 50.0'),
    ({'real_time_factor': -1}, r'real_time_factor: must be in \[0, 1000\] 1, got -1.0'),
    ({'cmd_timeout': math.nan}, r'cmd_timeout: must be finite, got nan'),
    ({'publish_clock': 1}, r'publish_clock: must be true or false, got int 1'),
    ({'variant': 'exact'}, r'variant: must be one of full, paper'),
    ({'odom_frame_id': ' '}, r'odom_frame_id: must not be empty'),
    ({'publish_rate_hz': 2000.0}, r'publish_rate_hz: must be <= physics_rate_hz'),
    ({'clock_rate_hz': 2000.0}, r'clock_rate_hz: must be <= physics_rate_hz'),
    ({'initial_theta1': 'x'}, r'initial_theta1: must be a real number, got str'),
    ({'real_time_factr': 1.0}, r'real_time_factr: unknown node parameter'),
    ({'lockstep_mode': True}, r'lockstep_mode: unknown node parameter'),  # a typo of lockstep
])
def test_bad_options_name_the_parameter_and_rule(values: dict, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        check_sim_node(values)


def test_an_int_for_a_double_option_becomes_a_double() -> None:
    opts = check_sim_node({'physics_rate_hz': 500, 'real_time_factor': 2})
    assert isinstance(opts.world.physics_rate_hz, float) and opts.world.physics_rate_hz == 500.0
    assert isinstance(opts.world.real_time_factor, float)


def test_one_declaration_per_option() -> None:
    """Each option is declared once, as a dataclass field.

    The names, the order of the files and docs, the defaults and the checks all come from it.
    """
    assert WorldOptions.names() + VehicleOptions.names() == SIM_NODE_OPTION_NAMES
    assert [o.name for o in SIM_NODE_OPTIONS] == list(SIM_NODE_OPTION_NAMES)
    for cls in (WorldOptions, VehicleOptions):
        defaults = cls()
        for declared in cls.declarations():
            assert isinstance(declared, Option) and declared.name
            assert getattr(defaults, declared.name) == declared.default
    with pytest.raises(ParameterError, match=r'^publish_clock: must be true or false, got str'):
        WorldOptions(publish_clock='yes')  # type: ignore[arg-type]  # checked on construction
    assert WorldOptions(real_time_factor=2).real_time_factor == 2.0  # type: ignore[arg-type]


def test_every_parameter_has_a_descriptor_with_description_and_range() -> None:
    known = SIM_PARAMETERS.known_names
    assert {s.name for s in PARAMETER_SPECS} | set(SIM_NODE_OPTION_NAMES) == known
    for name in known:
        d = SIM_PARAMETERS.descriptor(name)
        assert d.name == name and d.description and d.additional_constraints
    wheel = SIM_PARAMETERS.descriptor('wheel_radius')
    assert wheel.floating_point_range[0].to_value == 10.0
    assert not wheel.read_only
    assert SIM_PARAMETERS.descriptor('physics_rate_hz').read_only
    assert SIM_PARAMETERS.descriptor('variant').read_only
    assert not SIM_PARAMETERS.descriptor('real_time_factor').read_only


def test_rendered_parameter_file_round_trips(tmp_path: Path) -> None:
    path = tmp_path / 'monowheel.yaml'
    path.write_text(render_parameter_file(options={'real_time_factor': 0.0}), encoding='utf-8')
    values = load_parameter_file(path)
    assert vehicle_from_values(values, SIM_NODE_OPTION_NAMES) == MonowheelParams()
    opts = check_sim_node({k: v for k, v in values.items() if k in SIM_NODE_OPTION_NAMES})
    assert opts.world.real_time_factor == 0.0
    assert opts.vehicle.variant == 'full' and opts.world.publish_clock is True
    # Every option in order, but vehicles: rcl gives an empty list no type, so its line is an
    # example (commented out), and its default is the empty tuple.
    assert [n for n in SIM_NODE_OPTION_NAMES if n != 'vehicles'] == [
        k for k in values if k in SIM_NODE_OPTION_NAMES]
    assert opts.world.vehicles == ()
    assert "    # vehicles: ['/mw2=vehicle_b.yaml']" in path.read_text(encoding='utf-8')


def test_interfaces_doc_table_is_up_to_date() -> None:
    text = INTERFACES_DOC.read_text(encoding='utf-8')
    assert render_interfaces_doc(text) == text, 'run python -m monowheel_sim.tools.generate'


# ---------------------------------------------------------------------- stepper


def test_stepper_reproduces_simulate_with_commands_and_timeouts() -> None:
    """Commands at given steps, limits and the sim-time timeout: simulate()'s states exactly."""
    sim = Stepper(MODEL, 1e-3, (0.0, 0.0, 0.0, 0.0), cmd_timeout=0.25)
    script = {100: ('torque', 12.0), 400: ('brake', 50.0), 420: ('torque', -3.0)}
    states = [sim.state]
    for k in range(1000):
        if k in script:
            sim.command(*script[k])
        assert sim.step()
        states.append(sim.state)

    def ce(t: float) -> float:
        k = round(t / 1e-3)
        return 12.0 if 100 <= k < 350 else -3.0 if 420 <= k < 670 else 0.0

    def cb(t: float) -> float:
        return 50.0 if 400 <= round(t / 1e-3) < 650 else 0.0

    ref = simulate(MODEL, 1.0, dt=1e-3, engine_torque=ce, brake_torque=cb)
    assert [list(s) for s in states] == ref.state.tolist()
    assert sim.last_request == (ref.engine_torque[999], ref.brake_torque[999])
    assert sim.torque.timed_out and sim.brake.timed_out


@pytest.mark.parametrize('compiled', [False, True])
def test_run_in_chunks_is_step_by_step(compiled: bool) -> None:
    """Stepper.run(n), the node's hot path, gives exactly the states of n calls of step().

    Also with the compiled step (``compiled_physics``): bit for bit the CPython steps, through
    a brake lock and a timeout inside a chunk.
    """
    script = {0: ('torque', 9.0), 130: ('brake', 40.0), 137: ('torque', -2.0)}
    one = Stepper(MODEL, 1e-3, (0.0, 0.0, 0.0, 0.0), cmd_timeout=0.05)
    chunked = Stepper(MODEL, 1e-3, (0.0, 0.0, 0.0, 0.0), cmd_timeout=0.05, compiled=compiled)
    for k in range(300):
        if k in script:
            one.command(*script[k])
        assert one.step()
    starts = sorted({*script, 7, 60, 61, 200, 300})
    for a, b in itertools.pairwise(starts):
        if a in script:
            chunked.command(*script[a])
        assert chunked.run(b - a) == b - a
        if a == 137:  # the torque times out at 187, inside this chunk
            assert chunked.torque.timed_out
    assert (chunked.k, chunked.state, chunked.last_request) == (one.k, one.state, one.last_request)
    assert chunked.torque.timed_out and chunked.brake.timed_out
    assert all(type(v) is float for v in chunked.state)
    frozen = Stepper(MODEL, 1e-3, (0.0, 0.0, 0.0, 1e200), compiled=compiled)
    assert frozen.run(5) == 0 and frozen.k == 0 and 'step 0' in (frozen.failure or '')
    assert frozen.state == (0.0, 0.0, 0.0, 1e200, 0.0, 0.0, 0.0, 0.0)  # the last finite one


def test_bad_commands_are_rejected_and_the_last_valid_one_kept() -> None:
    sim = Stepper(MODEL, 1e-3, (0.0, 0.0, 0.0, 0.0))
    sim.command('torque', 4.0)
    for which, value, message in (('torque', math.nan, r'cmd_torque: must be finite, got nan'),
                                  ('torque', -math.inf, r'cmd_torque: must be finite'),
                                  ('brake', -0.5, r'cmd_brake: must be >= 0 N m, got -0.5')):
        with pytest.raises(CommandError, match=message):
            sim.command(which, value)
    assert sim.rejected == 3
    assert sim.requested() == (4.0, 0.0)


def test_a_non_finite_state_freezes_until_reset() -> None:
    sim = Stepper(MODEL, 1e-3, (0.0, 0.0, 0.0, 1e200))
    assert not sim.step()
    assert sim.failure is not None and 'step 0' in sim.failure
    k, state = sim.k, sim.state
    assert not sim.step() and (sim.k, sim.state) == (k, state)
    sim.reset((0.0, 0.0, 0.0, 0.0))
    assert sim.failure is None and sim.step() and sim.k == k + 1


def test_reset_keeps_time_and_clears_commands() -> None:
    sim = Stepper(MODEL, 1e-3, (0.0, 0.0, 0.0, 0.0))
    sim.command('torque', 5.0)
    for _ in range(50):
        sim.step()
    sim.reset((0.1, 0.0, 0.0, 0.0))
    assert sim.k == 50 and sim.time == 50 * 1e-3
    assert sim.state == (0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert sim.requested() == (0.0, 0.0)


# ---------------------------------------------------------------------- messages


def _sample(state: tuple[float, ...], ce: float, cb: float,
            model: MonowheelModel = MODEL) -> Sample:
    """Return a sample of ``state`` (4 values: rolling, slip 0; or 8), couples (ce, cb)."""
    x = model.check_state(state)
    return Sample(1_234_000_000, x, (ce, cb), model.evaluate(x, ce, cb))


def test_joint_efforts_are_the_couples_between_the_bodies() -> None:
    sample = _sample((0.1, 2.0, 0.3, 1.5), 6.0, 20.0)
    frame, wheel = joint_efforts(MODEL, sample)
    ev = sample.evaluation
    # The internal couples cancel; what is left is the ground's rolling resistance.
    assert frame + wheel == pytest.approx(-ev.rolling_couple, abs=1e-9)
    ne, eta = MODEL.params.engine_ratio, MODEL.params.drivetrain_efficiency
    assert ev.drive_couple == pytest.approx(eta * ne * 6.0)  # drive: after the losses
    assert wheel == pytest.approx(ev.drive_couple - ev.brake_couple - 0.5 * (1.5 - 0.3)
                                  - ev.rolling_couple)
    paper = MonowheelModel(MonowheelParams(), 'paper')
    s = _sample(sample.state, 6.0, 0.0, paper)
    assert joint_efforts(paper, s)[0] == 0.0


def test_state_messages_share_stamp_and_follow_rep103() -> None:
    msgs = StateMessages(MODEL, Frames())
    sample = _sample((0.2, 3.0, 0.0, 2.0), 0.0, 0.0)
    R = MODEL.params.wheel_radius
    js = msgs.joint_state(sample)
    odom = msgs.odometry(sample)
    pose = msgs.wheel_pose(sample)
    wrench = msgs.contact_wrench(sample)
    for m in (js, odom, pose, wrench):
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (1, 234_000_000)
    assert list(js.name) == ['frame_joint', 'wheel_joint', 'drive_joint']
    assert list(js.position) == [0.2, 3.0, 3.0 - 0.2]
    assert list(js.velocity) == [sample.state[2], sample.state[3],
                                 sample.state[3] - sample.state[2]]
    assert js.effort[2] == sample.evaluation.drive_couple
    assert odom.pose.pose.position.x == R * 3.0 and odom.twist.twist.linear.x == R * 2.0
    assert (odom.header.frame_id, odom.child_frame_id) == ('odom', 'base_link')
    assert pose.pose.orientation.y == math.sin(1.5)
    assert wrench.wrench.force.z == sample.evaluation.fy > 0.0
    assert wrench.header.frame_id == 'wheel_contact'
    markers = msgs.markers(sample).markers
    assert [m.id for m in markers] == [0, 1, 2, 3]
    cog = markers[3].pose.position
    phi = MODEL.params.body_cog_angle + 0.2
    assert cog.x == pytest.approx(R * 3.0 + 0.3 * math.cos(phi))
    assert cog.z == pytest.approx(R - 0.3 * math.sin(phi))


# ---------------------------------------------------------------------- the tyre's contact

#: A slippery road: a 400 N m brake from 3 m/s locks the wheel and the tyre skids for 1.97 s,
#: then rolls again (the brake still on), never lifting off and never looping the frame.
SLIPPERY = MonowheelModel(MonowheelParams(friction_coefficient=0.2,
                                          kinetic_friction_coefficient=0.16))
SKID_START = (0.0, 0.0, 0.0, 4.0)


@pytest.mark.parametrize('compiled', [False, True])
def test_stepper_reproduces_simulate_through_a_skid(compiled: bool) -> None:
    """Sliding and back to rolling: the node's stepper gives simulate()'s 8 values exactly."""
    ref = simulate(SLIPPERY, 2.1, dt=1e-3, brake_torque=400.0, initial_state=SKID_START)
    sim = Stepper(SLIPPERY, 1e-3, SKID_START, compiled=compiled)
    sim.command('brake', 400.0)
    states = [sim.state]
    for n in (1, 9, 300, 1000, 664, 1, 25, 100):  # chunks across the skid's end
        assert sim.run(n) == n
        states.append(sim.state)
    assert sim.k == 2100
    ks = list(itertools.accumulate((0, 1, 9, 300, 1000, 664, 1, 25, 100)))
    assert [list(s) for s in states] == ref.state[ks].tolist()
    slip_speed = ref.state[:, 5]
    end = next(k for k in range(1, 2101) if slip_speed[k] == 0.0)  # 1974 (2026-12-22)
    assert 1500 < end < 2000 and (slip_speed[1:end] > 0.0).all()
    assert (slip_speed[end:] == 0.0).all()
    assert ref.state[-1][4] > 2.0  # slid 2.46 m: x = R*theta2 + slip is not R*theta2


def _states() -> dict[str, tuple[float, ...]]:
    """Return a state in each contact mode (as the model decides it, couples (1, 0))."""
    return {'rolling': (0.1, 2.0, 0.3, 3.0, 0.05, 0.0, 0.0, 0.0),
            'sliding': (0.1, 2.0, 0.3, 3.0, 0.05, 0.4, 0.0, 0.0),
            'flight': (0.1, 2.0, 0.3, 3.0, 0.05, 0.4, 0.01, 0.5)}


@pytest.mark.parametrize('mode', ['rolling', 'sliding', 'flight'])
def test_odometry_follows_the_wheel_centre_with_slip_and_clearance(mode: str) -> None:
    """odom, /tf, wheel_pose and the markers put O at (R*theta2 + slip, 0, R + clearance)."""
    msgs = StateMessages(MODEL, Frames())
    sample = _sample(_states()[mode], 1.0, 0.0)
    assert sample.evaluation.contact == mode
    _, th2, _, w2, slip, u, z, zd = sample.state
    R = MODEL.params.wheel_radius
    odom = msgs.odometry(sample)
    p, v = odom.pose.pose.position, odom.twist.twist.linear
    assert (p.x, p.y, p.z) == (R * th2 + slip, 0.0, R + z)
    assert (v.x, v.y, v.z) == (R * w2 + u, 0.0, zd)
    t = msgs.transform(sample).transform.translation
    assert (t.x, t.y, t.z) == (p.x, p.y, p.z)
    pose = msgs.wheel_pose(sample).pose
    assert (pose.position.x, pose.position.z) == (p.x, p.z)
    assert pose.orientation.y == math.sin(th2 / 2)  # the wheel's own rotation, still theta2
    rim = msgs.markers(sample).markers[0].pose.position
    assert (rim.x, rim.z) == (p.x, p.z)


def test_tyre_contact_says_the_mode_and_reads_back() -> None:
    from sensor_msgs.msg import JointState

    from monowheel_sim.nodes.interfaces import (
        CONTACT_CODES,
        TYRE_CONTACT_NAMES,
        TYRE_CONTACT_TOPIC,
        TYRE_CONTACT_TYPE,
        tyre_contact,
    )

    assert TYRE_CONTACT_TOPIC == 'tyre_contact'
    assert TYRE_CONTACT_TYPE is JointState
    assert TYRE_CONTACT_NAMES == ('tyre_slip', 'tyre_clearance', 'tyre_contact_mode')
    assert CONTACT_CODES == {0: 'rolling', 1: 'sliding', -1: 'sliding', 2: 'flight'}
    msgs = StateMessages(MODEL, Frames())
    p = MODEL.params
    for mode, state in _states().items():
        sample = _sample(state, 1.0, 0.0)
        ev = sample.evaluation
        msg = msgs.tyre_contact(sample)
        wrench = msgs.contact_wrench(sample).wrench
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1, 234_000_000)
        assert list(msg.name) == list(TYRE_CONTACT_NAMES)
        code = {'rolling': 0, 'sliding': 1, 'flight': 2}[mode]
        assert list(msg.position) == [state[4], state[6], float(code)]
        assert list(msg.velocity) == [state[5], state[7], 0.0]
        assert list(msg.effort) == [ev.fx, ev.fy, 0.0]
        read = tyre_contact(msg)
        assert read is not None
        assert (read.mode, read.code, read.slip, read.slip_speed, read.clearance,
                read.clearance_rate, read.fx, read.fy) == (mode, code, *state[4:], ev.fx, ev.fy)
        assert (wrench.force.x, wrench.force.z) == (ev.fx, ev.fy)
        if mode == 'rolling':
            assert abs(ev.fx) <= p.friction_coefficient * ev.fy
        elif mode == 'sliding':  # the friction force itself, against the slip speed (> 0)
            assert ev.fx == -p.kinetic_friction_coefficient * ev.fy < 0.0
        else:  # no contact: no force, no rolling resistance
            assert (wrench.force.x, wrench.force.z, wrench.torque.y) == (0.0, 0.0, 0.0)
    spinning = _sample((0.0, 0.0, 0.0, 3.0, 0.0, -0.5, 0.0, 0.0), 1.0, 0.0)
    assert tyre_contact(msgs.tyre_contact(spinning)) == (
        'sliding', -1, 0.0, -0.5, 0.0, 0.0, spinning.evaluation.fx, spinning.evaluation.fy)
    # Not a tyre_contact message: None, whatever is missing or wrong.
    assert tyre_contact(JointState(name=['tyre_slip'], position=[0.0])) is None
    for bad in (0.5, 3.0, math.nan, math.inf):
        msg = JointState(name=list(TYRE_CONTACT_NAMES), position=[0.0, 0.0, bad],
                         velocity=[0.0] * 3, effort=[0.0] * 3)
        assert tyre_contact(msg) is None, bad
    assert tyre_contact(JointState(name=list(TYRE_CONTACT_NAMES), position=[0.0] * 3)) is None


def _vehicle_status(model: MonowheelModel, samples: list[tuple[float, ...]],
                    now: tuple[float, ...]) -> tuple[bytes, str, dict[str, str]]:
    """Return the vehicle status after a window of ``samples`` (couples 0) at ``now``."""
    from types import SimpleNamespace

    from monowheel_sim.nodes import sim_diagnostics
    from monowheel_sim.nodes.sim_vehicle import Vehicle

    window = sim_diagnostics.Window(0, 0)
    totals = sim_diagnostics.Totals()
    holder = SimpleNamespace(window=window, model=model, totals=totals)
    for state in samples:  # the node's own fold of a published sample
        Vehicle.track(holder, _sample(state, 0.0, 0.0, model))  # type: ignore[arg-type]
    sim = Stepper(model, 1e-3, now)
    _, status = sim_diagnostics.vehicle_statuses('/mw/sim_node', window, sim, model, totals)
    assert status.name == '/mw/sim_node: vehicle'
    return status.level, status.message, {kv.key: kv.value for kv in status.values}


def test_vehicle_diagnostics_say_what_the_tyre_does() -> None:
    from diagnostic_msgs.msg import DiagnosticStatus

    states = _states()
    rolling, sliding, flight = states['rolling'], states['sliding'], states['flight']
    level, message, values = _vehicle_status(MODEL, [rolling, sliding], sliding)
    assert level == DiagnosticStatus.WARN
    assert message == 'tyre sliding: slip speed 0.4 m/s (slip 0.05 m)'
    assert (values['contact'], values['contact_window']) == ('sliding', 'rolling, sliding')
    assert (values['slip_m'], values['slip_speed_m_s'], values['clearance_m']) == (
        '0.05', '0.4', '0')
    level, message, values = _vehicle_status(MODEL, [sliding, flight], flight)
    assert level == DiagnosticStatus.WARN
    assert message == 'tyre in flight: clearance 0.01 m, clearance rate 0.5 m/s'
    assert (values['contact'], values['contact_window']) == ('flight', 'sliding, flight')
    assert (values['clearance_peak_m'], values['slip_speed_peak_m_s']) == ('0.01', '0.4')
    # Rolling samples only: the slip margin and Fy of those; none rolling: n/a.
    assert (values['slip_margin_max'], values['normal_force_min_n'].startswith('1')) == (
        'n/a', True)
    # Rolling again: still WARN for this window, which saw the skid.
    level, message, values = _vehicle_status(MODEL, [sliding, rolling], rolling)
    assert level == DiagnosticStatus.WARN
    assert message.startswith('tyre rolling now, after sliding since the last report')
    assert values['contact'] == 'rolling'
    ev = _sample(rolling, 0.0, 0.0).evaluation
    margin = abs(ev.fx) / (MODEL.params.friction_coefficient * ev.fy)
    assert values['slip_margin_max'] == f'{margin:.6g}'
    level, message, values = _vehicle_status(MODEL, [rolling], rolling)
    assert (level, message, values['contact_window']) == (DiagnosticStatus.OK, 'ok', 'rolling')
    # The paper variant's tyre always rolls: where that fails, it says so, as before.
    paper = MonowheelModel(MonowheelParams(friction_coefficient=0.01,
                                           kinetic_friction_coefficient=0.01), 'paper')
    level, message, values = _vehicle_status(paper, [(0.5, 0.0, 0.0, 3.0)], (0.0,) * 4)
    assert level == DiagnosticStatus.WARN and 'the tyre would slide' in message
    assert values['contact'] == 'rolling' and float(values['slip_margin_max']) >= 1.0


def test_on_a_grade_the_frame_angle_is_from_hanging_and_odom_is_the_road_s() -> None:
    """A frame hanging at rest on a grade reads theta1 = road_grade: 0 from hanging, upright."""
    grade = 0.2
    model = MonowheelModel(MonowheelParams(road_grade=grade))
    hanging = (grade, 1.0, 0.0, 0.0)
    level, message, values = _vehicle_status(model, [hanging], hanging)
    assert (level, message) == (b'\x00', 'ok')  # DiagnosticStatus.OK
    assert (values['frame_angle_peak_rad'], values['overturned']) == ('0', 'false')
    # The CoG 0.1 rad above the true horizontal (forward), though still below the road's
    # (alpha + theta1 = 0.1 rad from it): overturned.
    past = (0.1 - 0.5 * math.pi, 1.0, 0.0, 0.0)
    _, message, values = _vehicle_status(model, [past], past)
    assert values['overturned'] == 'true' and 'frame past horizontal' in message
    assert values['frame_angle_peak_rad'] == f'{0.5 * math.pi + 0.1:.6g}'
    # odom is in the road's axes: x along the road, z its normal (no rotation by the grade).
    sample = _sample(hanging, 0.0, 0.0, model)
    odom = StateMessages(model, Frames()).odometry(sample).pose.pose
    R = model.params.wheel_radius
    assert (odom.position.x, odom.position.z) == (R * 1.0, R)
    assert (odom.orientation.y, odom.orientation.w) == (0.0, 1.0)
