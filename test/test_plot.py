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
"""``plot``: PNG figures from a bag (several layouts) and from the ``simulate`` CSV; bad inputs."""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys
from typing import Any

from bag_helpers import sim_messages, write_bag, write_record_bag
import numpy as np
import pytest
from ros_helpers import ROOT

from monowheel_sim.tools import plot, simulate


def png_size(path: Path) -> tuple[int, int]:
    import matplotlib.image
    image = matplotlib.image.imread(path)
    assert image.std() > 0.0  # not a blank canvas
    return image.shape[0], image.shape[1]


@pytest.mark.parametrize(('storage', 'ros2_layout'), [('mcap', False), ('sqlite3', True)])
def test_png_from_a_small_bag(tmp_path: Path, storage: str, ros2_layout: bool,
                              capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / 'bag'
    write_bag(bag, sim_messages(), storage=storage, ros2_layout=ros2_layout)
    assert plot.main([str(bag)]) == 0
    out = tmp_path / 'bag.png'
    assert out.stat().st_size > 10_000
    height, width = png_size(out)
    assert height > 1000 and width > 800
    assert '"default vehicle: bag"' in capsys.readouterr().out


def test_bag_data_has_every_panel(tmp_path: Path) -> None:
    from monowheel_sim.model import MonowheelParams

    bag = tmp_path / 'bag'
    write_bag(bag, sim_messages(50))
    data = plot.read_bag(bag, MonowheelParams())
    assert len(data.t) == 50 and data.t[0] == 0.0
    assert len(data.force_t) == 50
    assert data.engine_torque[-1] == pytest.approx(2.0)
    assert data.slip_margin[0] == pytest.approx(20.0 / (MonowheelParams().friction_coefficient
                                                        * 1500.0))
    assert data.energy[-1] > data.energy[0]
    assert data.work[-1] > 0.0


def test_png_from_the_simulate_csv_names_the_vehicle(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]
                                                     ) -> None:
    csv_path = tmp_path / 'run.csv'
    assert simulate.main(['--duration', '3', '--segments', '0:2:0, 2:0:50',
                          '--out', str(csv_path)]) == 0
    out = tmp_path / 'figs' / 'run.png'
    params = ROOT / 'config' / 'monowheel.yaml'
    assert plot.main([str(csv_path), '--params', str(params), '--out', str(out)]) == 0
    assert '"vehicle monowheel: run.csv"' in capsys.readouterr().out
    assert out.stat().st_size > 10_000
    png_size(out)
    data = plot.read_csv(csv_path)
    assert data.t[-1] == pytest.approx(3.0)
    assert data.speed.max() > 0.0


def run_plot(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', 'monowheel_sim.tools.plot', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120, check=False)


def test_help_and_bad_input_path(tmp_path: Path) -> None:
    done = run_plot('--help')
    assert done.returncode == 0
    assert '--params' in done.stdout and '--out' in done.stdout
    missing = tmp_path / 'no_such_bag'
    done = run_plot(str(missing))
    assert done.returncode == 2
    assert f'plot: error: {missing}: no such file or directory' in done.stderr
    assert not list(tmp_path.iterdir())


def test_bad_inputs_give_status_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad_csv = tmp_path / 'bad.csv'
    bad_csv.write_text('a,b\n1,2\n')
    assert plot.main([str(bad_csv)]) == 2
    assert 'not a simulate CSV' in capsys.readouterr().err
    empty = tmp_path / 'empty'
    empty.mkdir()
    assert plot.main([str(empty)]) == 2
    assert r'no .mcap or .db3 file' in capsys.readouterr().err
    bag = tmp_path / 'bag'
    write_bag(bag, [m for m in sim_messages(20) if m[0] != '/joint_states'])
    assert plot.main([str(bag)]) == 2
    assert 'no joint_states in the bag' in capsys.readouterr().err
    assert plot.main([str(bag), '--params', str(tmp_path / 'nope.yaml')]) == 2
    assert 'nope.yaml' in capsys.readouterr().err


def lagging_bag(path: Path, n: int = 300, applied: Any = None, powertrain: bool = False
                ) -> tuple[list[int], int]:
    """Write a bag as a lagging recorder leaves it: bag times bunched, up to 0.8 s ahead.

    joint_states / contact_wrench: header stamps every 10 ms from 5 s, sent (publish time,
    wall clock) every 10/3 ms, received (bag time) in bursts every 0.5 s, 0.3 s late.
    cmd_torque: 2 N m sent before the first state, 6 N m sent just after state 150 and
    received at once (its bag time before the lagging states'). Returns the header stamps
    and the index of the first state the 6 N m applies to. ``applied(k)``, if given, is the
    engine couple the sim reports in its joint efforts at state k (brake off), else 0; with
    ``powertrain`` also in ``powertrain_states``, as sim_node publishes it.
    """
    from bag_helpers import TYPESTORE

    from monowheel_sim.model import MonowheelParams

    t = TYPESTORE.types
    header = t['std_msgs/msg/Header']
    wall0 = 1_800_000_000 * 1_000_000_000
    stamps = [5_000_000_000 + k * 10_000_000 for k in range(n)]
    sent = [wall0 + k * 10_000_000 // 3 for k in range(n)]
    received = [5_300_000_000 + ((k // 50) + 1) * 500_000_000 for k in range(n)]

    def stamp(ns: int) -> Any:
        return t['builtin_interfaces/msg/Time'](sec=ns // 1_000_000_000,
                                                 nanosec=ns % 1_000_000_000)

    messages: list[tuple[str, int, int, Any]] = [
        ('/cmd_torque', 5_000_000_000, wall0 - 1_000_000, t['std_msgs/msg/Float64'](data=2.0))]
    vec = t['geometry_msgs/msg/Vector3']
    params = MonowheelParams()
    for k in range(n):
        w2 = 0.05 * k
        effort = np.zeros(2)
        if applied is not None:  # sim_node's frame effort, full model, brake off
            drive = params.drivetrain_efficiency * params.engine_ratio * applied(k)
            effort[0] = -(drive - params.bearing_damping * w2)
        js = t['sensor_msgs/msg/JointState'](
            header=header(stamp=stamp(stamps[k]), frame_id=''),
            name=['frame_joint', 'wheel_joint'], position=np.array([0.0, 0.0005 * k * k]),
            velocity=np.array([0.0, w2]), effort=effort)
        wrench = t['geometry_msgs/msg/WrenchStamped'](
            header=header(stamp=stamp(stamps[k]), frame_id='contact'),
            wrench=t['geometry_msgs/msg/Wrench'](force=vec(x=20.0 + k, y=0.0, z=1500.0),
                                                 torque=vec(x=0.0, y=0.0, z=0.0)))
        messages.append(('/joint_states', received[k], sent[k], js))
        messages.append(('/contact_wrench', received[k], sent[k], wrench))
        if powertrain and applied is not None:
            ce = applied(k)
            drive = params.drivetrain_efficiency * params.engine_ratio * ce
            messages.append(('/powertrain_states', received[k], sent[k],
                             t['sensor_msgs/msg/JointState'](
                header=header(stamp=stamp(stamps[k]), frame_id=''),
                name=['engine', 'drivetrain', 'brake'], position=np.array([]),
                velocity=np.array([params.engine_ratio * w2, w2, w2]),
                effort=np.array([ce, drive, 0.0]))))
        if k == 150:
            messages.append(('/cmd_torque', stamps[k], sent[k] + 1_000_000,
                             t['std_msgs/msg/Float64'](data=6.0)))
    messages.sort(key=lambda m: m[1])
    topics = {'/joint_states': 'sensor_msgs/msg/JointState',
              '/contact_wrench': 'geometry_msgs/msg/WrenchStamped',
              '/cmd_torque': 'std_msgs/msg/Float64'}
    if powertrain:
        topics['/powertrain_states'] = 'sensor_msgs/msg/JointState'
    write_record_bag(path, messages, topics=topics)
    return stamps, 151


def test_times_are_header_stamps_not_receive_stamps(tmp_path: Path) -> None:
    from monowheel_sim.model import MonowheelParams, limit_couples

    params = MonowheelParams()
    bag = tmp_path / 'bag'
    stamps, switch = lagging_bag(bag)
    data = plot.read_bag(bag, params)
    expected_t = (np.array(stamps) - stamps[0]) * 1e-9
    assert np.array_equal(data.t, expected_t)
    assert np.array_equal(data.force_t, expected_t)
    assert np.array_equal(data.fx, 20.0 + np.arange(len(stamps)))
    # The command takes effect from the first state the sim published after it was sent.
    ne = params.engine_ratio
    requested = np.where(np.arange(len(stamps)) >= switch, 6.0, 2.0)
    expected_ce = [limit_couples(params, float(c), 0.0, ne * w2)[0]
                   for c, w2 in zip(requested, data.state[:, 3], strict=True)]
    assert np.array_equal(data.engine_torque, expected_ce)
    # The engine's work is integrated over the header-stamped series.
    power = np.array([ne * c * w2 for c, w2 in zip(expected_ce, data.state[:, 3], strict=True)])
    work = np.sum(0.5 * np.diff(expected_t) * (power[1:] + power[:-1]))
    assert data.work[-1] == pytest.approx(work, rel=1e-9)
    # A run's window in sim time: nothing after t1 (the demo's end of the profile).
    cropped = plot.read_bag(bag, params, stamps[0], stamps[199])
    assert np.array_equal(cropped.t, expected_t[:200])
    assert cropped.force_t[-1] == expected_t[199]


def test_unwritable_out_gives_one_line(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    write_bag(bag, sim_messages(20))
    a_file = tmp_path / 'file'
    a_file.write_text('x')
    a_dir = tmp_path / 'adir.png'  # a directory where the PNG should go
    a_dir.mkdir()
    cases = [(a_dir, 'Is a directory'), (a_file / 'x.png', 'is not a directory'),
             (tmp_path / 'x.nope', 'Format')]
    for out, reason in cases:
        done = run_plot(str(bag), '--out', str(out))
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and 'Traceback' not in done.stderr, done.stderr
        assert lines[0].startswith(f'plot: error: cannot write {out}: '), lines
        assert reason in lines[0], lines


@pytest.mark.skipif(subprocess.run(['unshare', '-m', 'true'], capture_output=True,
                                   check=False).returncode != 0,
                    reason='needs a private mount namespace (unshare -m)')
def test_read_only_out_gives_one_line(tmp_path: Path) -> None:
    bag = tmp_path / 'bag'
    write_bag(bag, sim_messages(20))
    mnt = tmp_path / 'mnt'
    mnt.mkdir()
    script = (f'mount -t tmpfs -o ro tmpfs {mnt} || exit 97; '
              f'exec "$@" {bag} --out {mnt}/fig.png')
    done = subprocess.run(['unshare', '-m', 'bash', '-c', script, 'bash', sys.executable, '-m',
                           'monowheel_sim.tools.plot'], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip().splitlines() == [
        f'plot: error: cannot write {mnt}/fig.png: Read-only file system']


@pytest.mark.parametrize('powertrain', [True, False])
def test_engine_couple_is_what_the_sim_applied(tmp_path: Path, powertrain: bool) -> None:
    """powertrain_states (or, in an older bag, the joint efforts) say what the sim applied.

    Here the sim applied 6 N m from state 151 but, as if its command timeout had struck,
    nothing over states 200 to 219: the couples and the engine's work follow what the sim
    reports, not the commands.
    """
    from monowheel_sim.model import MonowheelParams

    params = MonowheelParams()

    def applied(k: int) -> float:
        return 0.0 if 200 <= k < 220 else (6.0 if k >= 151 else 2.0)

    bag = tmp_path / 'bag'
    stamps, _ = lagging_bag(bag, applied=applied, powertrain=powertrain)
    data = plot.read_bag(bag, params)
    assert data.engine_source == ('powertrain_states' if powertrain
                                  else "the frame joint's effort")
    expected = np.array([applied(k) for k in range(len(stamps))])
    assert data.engine_torque == pytest.approx(expected, abs=1e-9)
    t = (np.array(stamps) - stamps[0]) * 1e-9
    power = params.engine_ratio * expected * data.state[:, 3]
    work = np.sum(0.5 * np.diff(t) * (power[1:] + power[:-1]))
    assert data.work[-1] == pytest.approx(work, rel=1e-9)


def test_state_samples_lost_before_the_bag_are_counted(tmp_path: Path) -> None:
    """A stamp that joint_states has and contact_wrench lacks is counted for contact_wrench.

    Stamps before the last topic's first sample or after the first topic's last one are
    edges of the recording (subscriptions start and stop one by one), not losses.
    """
    from monowheel_sim.model import MonowheelParams

    dt = 10_000_000
    gone = {5_000_000_000 + k * dt for k in (0, 50, 51, 199)}  # an edge, two inside, an edge
    messages = [(topic, stamp, msg) for topic, stamp, msg in sim_messages()
                if not (topic == '/contact_wrench' and stamp in gone)]
    bag = tmp_path / 'bag'
    write_bag(bag, messages)
    data = plot.read_bag(bag, MonowheelParams())
    assert data.missing == {'joint_states': 0, 'contact_wrench': 2}
    whole = tmp_path / 'whole'
    write_bag(whole, sim_messages())
    assert plot.read_bag(whole, MonowheelParams()).missing == {'joint_states': 0,
                                                               'contact_wrench': 0}


# ---------------------------------------------------------------- the tyre's contact modes


def test_contact_intervals_run_from_the_first_sample_in_a_mode_to_the_next_out_of_it() -> None:
    t = np.arange(8) * 0.5
    contact = np.array(['rolling', 'sliding', 'sliding', 'flight', 'rolling', 'rolling',
                        'sliding', 'sliding'])
    assert plot.contact_intervals(t, contact) == {'sliding': [(0.5, 1.5), (3.0, 3.5)],
                                                  'flight': [(1.5, 2.0)]}
    assert plot.contact_intervals(t, np.full(8, 'rolling')) == {'sliding': [], 'flight': []}


@pytest.fixture(scope='module')
def gerbil_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Write the CSV of a 6 N m engine step for 3 s (the tyre spins, lifts off and lands)."""
    path = tmp_path_factory.mktemp('gerbil') / 'run.csv'
    assert simulate.main(['--duration', '3', '--segments', '0:6:0', '--every', '5',
                          '--out', str(path)]) == 0
    return path


def test_csv_with_the_tyre_contact_shades_the_modes_in_a_sixth_panel(
        gerbil_csv: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = plot.read_csv(gerbil_csv)
    assert data.contact is not None and data.slip_speed is not None
    assert data.clearance is not None
    assert set(data.contact.tolist()) == {'rolling', 'sliding', 'flight'}
    rolling = data.contact == 'rolling'
    assert np.all(data.slip_speed[rolling] == 0.0) and np.all(data.clearance[rolling] == 0.0)
    assert np.all(np.isnan(data.slip_margin[~rolling]))
    assert np.all(np.isfinite(data.slip_margin[rolling]))
    assert data.clearance.max() > 0.1
    out = tmp_path / 'run.png'
    assert plot.main([str(gerbil_csv), '--out', str(out)]) == 0
    capsys.readouterr()
    height, _ = png_size(out)
    assert height == 1500  # six panels of 2.5 in at 100 dpi


def test_the_figure_shades_where_the_tyre_slides_or_flies(gerbil_csv: Path,
                                                         tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch
                                                         ) -> None:
    import matplotlib.figure

    data = plot.read_csv(gerbil_csv)
    saved: list[Any] = []
    monkeypatch.setattr(matplotlib.figure.Figure, 'savefig',
                        lambda fig, *_a, **_k: saved.append(fig))
    plot.plot_run(data, tmp_path / 'x.png', 'test')
    (fig,) = saved
    spans = plot.contact_intervals(data.t, data.contact)
    count = len(spans['sliding']) + len(spans['flight'])
    assert len(spans['sliding']) >= 2 and len(spans['flight']) >= 1
    primary = fig.axes[:6]
    for ax in primary:  # every panel is shaded over the same intervals
        assert len(ax.patches) == count
    tyre = primary[4]
    labels = [t.get_text() for t in tyre.get_legend().get_texts()]
    assert labels == ["slip speed x' - R*theta2'", 'clearance', 'tyre sliding',
                      'tyre in flight']
    speed_labels = [t.get_text() for t in primary[0].get_legend().get_texts()]
    assert speed_labels == ['speed dx/dt', "rim speed R*theta2'"]


def test_a_csv_from_before_the_contact_model_plots_as_before(gerbil_csv: Path,
                                                            tmp_path: Path) -> None:
    import csv

    with gerbil_csv.open() as f:
        rows = list(csv.reader(f))
    keep = [i for i, name in enumerate(rows[0]) if name not in simulate.CONTACT_COLUMNS]
    old = tmp_path / 'old.csv'
    old.write_text('\n'.join(','.join(r[i] for i in keep) for r in rows) + '\n')
    data = plot.read_csv(old)
    assert data.contact is None and data.slip_speed is None and data.clearance is None
    assert len(data.t) == len(rows) - 1
    out = tmp_path / 'old.png'
    assert plot.main([str(old), '--out', str(out)]) == 0
    assert png_size(out)[0] == 1250  # the five panels


def test_a_csv_with_an_unknown_contact_mode_is_one_line(gerbil_csv: Path, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    bad = tmp_path / 'bad.csv'
    bad.write_text(gerbil_csv.read_text().replace(',flight\n', ',flying\n', 1))
    assert plot.main([str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and "unknown contact mode 'flying'" in err


def contact_bag(path: Path, duration: float, tyre_topic: bool) -> tuple[Any, Any]:
    """Write a bag as sim_node publishes a 6 N m engine step, every 10 ms; return (run, model).

    joint_states, contact_wrench, odom (the wheel centre at (R theta2 + slip, R + clearance),
    its rates) and, with ``tyre_topic``, tyre_contact (slip, slip speed and Fx; clearance, its
    rate and Fy; the mode's code), all with the state's stamp.
    """
    from bag_helpers import TYPESTORE

    from monowheel_sim.model import MonowheelModel, MonowheelParams
    from monowheel_sim.model import simulate as run_model

    t = TYPESTORE.types
    model = MonowheelModel(MonowheelParams())
    R = model.params.wheel_radius
    run = run_model(model, duration, engine_torque=6.0)
    header = t['std_msgs/msg/Header']
    vec = t['geometry_msgs/msg/Vector3']
    messages: list[tuple[str, int, Any]] = []
    for k in range(0, len(run.time), 10):
        x = tuple(float(v) for v in run.state[k])
        ev = model.evaluate(x, 6.0, 0.0)
        stamp_ns = 5_000_000_000 + k * 1_000_000
        h = header(stamp=t['builtin_interfaces/msg/Time'](sec=stamp_ns // 1_000_000_000,
                                                           nanosec=stamp_ns % 1_000_000_000),
                   frame_id='')
        messages.append(('/joint_states', stamp_ns, t['sensor_msgs/msg/JointState'](
            header=h, name=['frame_joint', 'wheel_joint'], position=np.array(x[:2]),
            velocity=np.array(x[2:4]), effort=np.zeros(2))))
        messages.append(('/contact_wrench', stamp_ns, t['geometry_msgs/msg/WrenchStamped'](
            header=h, wrench=t['geometry_msgs/msg/Wrench'](
                force=vec(x=ev.fx, y=0.0, z=ev.fy), torque=vec(x=0.0, y=0.0, z=0.0)))))
        pose = t['geometry_msgs/msg/Pose'](
            position=t['geometry_msgs/msg/Point'](x=R * x[1] + x[4], y=0.0, z=R + x[6]),
            orientation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0))
        twist = t['geometry_msgs/msg/Twist'](linear=vec(x=R * x[3] + x[5], y=0.0, z=x[7]),
                                              angular=vec(x=0.0, y=0.0, z=0.0))
        messages.append(('/odom', stamp_ns, t['nav_msgs/msg/Odometry'](
            header=h, child_frame_id='base_link',
            pose=t['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=np.zeros(36)),
            twist=t['geometry_msgs/msg/TwistWithCovariance'](twist=twist,
                                                             covariance=np.zeros(36)))))
        if tyre_topic:
            messages.append(('/tyre_contact', stamp_ns, t['sensor_msgs/msg/JointState'](
                header=h, name=list(plot.TYRE_CONTACT_NAMES),
                position=np.array([x[4], x[6], float(ev.mode[3])]),
                velocity=np.array([x[5], x[7], 0.0]), effort=np.array([ev.fx, ev.fy, 0.0]))))
    topics = {'/joint_states': 'sensor_msgs/msg/JointState',
              '/contact_wrench': 'geometry_msgs/msg/WrenchStamped',
              '/odom': 'nav_msgs/msg/Odometry'}
    if tyre_topic:
        topics['/tyre_contact'] = 'sensor_msgs/msg/JointState'
    write_bag(path, messages, topics=topics)
    return run, model


@pytest.mark.parametrize('tyre_topic', [True, False])
def test_a_bag_gives_the_tyre_contact(tmp_path: Path, tyre_topic: bool) -> None:
    """From tyre_contact (sim_node's mode and state), else from odom and contact_wrench."""
    from monowheel_sim.model import MonowheelParams

    bag = tmp_path / 'bag'
    run, model = contact_bag(bag, 3.0, tyre_topic)
    data = plot.read_bag(bag, MonowheelParams())
    state = run.state[::10]
    assert data.contact is not None and data.slip_speed is not None
    assert data.clearance is not None
    R = model.params.wheel_radius
    expected = np.array([model.evaluate(tuple(x), 6.0, 0.0).contact for x in state])
    assert set(expected.tolist()) == {'rolling', 'sliding', 'flight'}
    if tyre_topic:  # the sim's own values
        assert np.array_equal(data.contact, expected)
        assert np.array_equal(data.slip_speed, state[:, 5])
        assert np.array_equal(data.clearance, state[:, 6])
        assert np.array_equal(data.energy, [model.energy(tuple(x)) for x in state])
    else:
        # The mode the state implies: where the state still rolls and the step that starts
        # there slides or lifts off, odom cannot tell.
        implied = np.where((state[:, 6] > 0.0) | (state[:, 7] > 0.0) | (expected == 'flight'),
                           'flight', np.where(state[:, 5] != 0.0, 'sliding', 'rolling'))
        assert np.array_equal(data.contact, implied)
        assert np.mean(data.contact == expected) > 0.97
        rolling = state[:, 5] == 0.0
        assert np.all(data.slip_speed[rolling] == 0.0)  # exact: x' - R theta2' of a rolling tyre
        assert data.slip_speed == pytest.approx(state[:, 5], abs=1e-12)
        assert data.clearance == pytest.approx(state[:, 6], abs=1e-12)
        assert data.energy == pytest.approx([model.energy(tuple(x)) for x in state],
                                            rel=1e-9, abs=1e-6)
    assert data.x == pytest.approx(R * state[:, 1] + state[:, 4], abs=1e-12)
    assert data.speed == pytest.approx(R * state[:, 3] + state[:, 5], abs=1e-12)
    assert np.all(np.isnan(data.slip_margin[data.contact != 'rolling']))
    out = tmp_path / 'bag.png'
    assert plot.main([str(bag), '--out', str(out)]) == 0
    assert png_size(out)[0] == 1500
