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
"""Start-up of the nodes through their console scripts, as ``ros2 run`` starts them.

No silent defaults: a parameter file that gives the node nothing stops it. Every start-up
error is one line naming the file or the parameter, and exit status 2, never a traceback; Ctrl-C
at any moment after Python has started our code is a quiet exit with status 0.
"""

from __future__ import annotations

from pathlib import Path
import re
import signal
import subprocess
import sys
import time

from nav_msgs.msg import Odometry
import pytest
from ros_helpers import TIMEOUT, Probe, domain_id_for, ros_env

from monowheel_sim.config import render_parameter_file
from monowheel_sim.launcher import ENTRY_POINTS
from monowheel_sim.model import MonowheelParams
from monowheel_sim.tools import simulate

ROOT = Path(__file__).resolve().parents[1]
DOMAIN = domain_id_for(__name__)
BIN = Path(sys.executable).parent
VEHICLE_09 = render_parameter_file(MonowheelParams(wheel_radius=0.9))


def script(name: str) -> str:
    path = BIN / name
    if not path.exists():
        pytest.skip(f'{path} is not installed (run the tests through scripts/test)')
    return str(path)


def run(name: str, *ros_args: str, timeout: float = TIMEOUT) -> subprocess.CompletedProcess:
    return subprocess.run([script(name), '--ros-args', *ros_args], env=ros_env(DOMAIN),
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert 'Traceback' not in err
    return lines[0]


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding='utf-8')
    return path


#: The layout of earlier releases: everything in one section for sim_node in the root namespace.
ROOT_SECTION = render_parameter_file(MonowheelParams(wheel_radius=0.9), 'sim_node',
                                     vehicle_section='sim_node')


@pytest.mark.parametrize(('name', 'text', 'ros_args', 'message'), [
    # The README's example: a copy of the vehicle file with the section for the root namespace
    # only, run in a namespace. It ran the default vehicle without a word.
    ('mine.yaml', ROOT_SECTION, ['-r', '__ns:=/mw1'],
     r'mine\.yaml: no section for node /mw1/sim_node \(sections: sim_node:\); .*'
     r'/\*\*/sim_node: in any namespace'),
    ('typo.yaml', ROOT_SECTION.replace('sim_node:', 'sim_nod:'), [],
     r'typo\.yaml: no section for node /sim_node \(sections: sim_nod:\)'),
    ('other.yaml', ROOT_SECTION.replace('sim_node:', 'controller_node:'), [],
     r'other\.yaml: no section for node /sim_node \(sections: controller_node:\)'),
    ('empty.yaml', '', [], r'empty\.yaml: no parameters at all \(empty, or comments only\)'),
    ('comments.yaml', '# a vehicle\n# to come\n', [], r'comments\.yaml: no parameters at all'),
    ('nothing.yaml', 'sim_node:\n  ros__parameters: {}\n', [],
     r'nothing\.yaml: the sections for node /sim_node \(sim_node\) hold no parameters'),
    ('null.yaml', 'sim_node:\n  ros__parameters:\n    wheel_radius:\n', [],
     r'null\.yaml: No value at line 3'),
    ('malformed.yaml', 'sim_node:\n  ros__parameters:\n    wheel_radius: [0.7\n', [],
     r'malformed\.yaml: malformed YAML at line 4'),
    ('flat.yaml', 'wheel_radius: 0.9\n', [],
     r'flat\.yaml: Cannot have a value before ros__parameters at line 1'),
    ('list.yaml', 'sim_node:\n  ros__parameters:\n    wheel_radius: []\n', [],
     r'invalid parameter: no value for wheel_radius \(.*list\.yaml, section sim_node\)'),
    ('string.yaml', 'sim_node:\n  ros__parameters:\n    wheel_radius: null\n', [],
     r"invalid parameter: wheel_radius: must be a real number, got str 'null'"),
    ('far.yaml', re.sub(r'body_cog_distance:( +)0\.3 ', r'body_cog_distance:\g<1>2.0 ',
                        VEHICLE_09), [],
     r'invalid parameter: body_cog_distance: must be < rim_drive_radius \(0\.7 m\)'),
])
def test_a_file_that_gives_the_node_nothing_or_is_bad_stops_it(
        tmp_path: Path, name: str, text: str, ros_args: list[str], message: str) -> None:
    path = write(tmp_path, name, text)
    done = run('sim_node', *ros_args, '--params-file', str(path))
    assert done.returncode == 2, done.stderr
    line = one_line(done.stderr)
    assert line.startswith('[FATAL] [sim_node]: '), line
    assert re.search(message, line), line


@pytest.mark.parametrize(('ros_args', 'message'), [
    (['--params-file', 'no/such/file.yaml'],
     r'no/such/file\.yaml: cannot read parameter file: No such file or directory'),
    (['--params-file', '.'], r'\.: cannot read parameter file: Is a directory'),
    (['-p', 'wheel_radius:='], r'-p wheel_radius:=: a parameter override is NAME:=VALUE'),
    (['-p', 'wheel_radius:=[]'], r'no value for wheel_radius \(-p wheel_radius:=\[\]\)'),
    (['-p', 'wheel_radius:=abc'], r"wheel_radius: must be a real number, got str 'abc'"),
    (['-p', 'initial_theta2_dot:=1e300'], r'initial_theta2_dot: must be in \[-10000, 10000\]'),
    (['-p', 'wheel_mass:=1e-300'], r'wheel_mass: must be >= 0\.1 kg, got 1e-300'),
    (['-p', 'wheel_radiuss:=0.8'], r'wheel_radiuss: unknown parameter for sim_node'),
    (['-r', 'bad rule'], r'invalid ROS arguments: .*remap rule'),
])
def test_every_start_up_error_is_one_line_and_status_2(ros_args: list[str], message: str
                                                        ) -> None:
    done = run('sim_node', *ros_args)
    assert done.returncode == 2, done.stderr
    line = one_line(done.stderr)
    assert re.search(message, line), line


def test_an_override_that_a_later_section_shadows_stops_the_node(tmp_path: Path) -> None:
    # rcl adds -p to the file's /** section; a section for the node after it wins. The node
    # ran with the file's value, silently, when the generated file put /** first.
    path = write(tmp_path, 'order.yaml', '/**:\n  ros__parameters:\n    cmd_timeout: 1.0\n'
                                         '/**/sim_node:\n  ros__parameters:\n'
                                         '    cmd_timeout: 2.0\n')
    done = run('sim_node', '--params-file', str(path), '-p', 'cmd_timeout:=0.25')
    assert done.returncode == 2
    assert re.search(r'cmd_timeout: -p cmd_timeout:=0\.25 did not take effect \(cmd_timeout '
                     r'is 2\.0\): rcl adds -p overrides to the /\*\* section of .*order\.yaml',
                     one_line(done.stderr))


def test_overrides_win_over_the_generated_file() -> None:
    probe = Probe(DOMAIN)
    proc = subprocess.Popen([script('sim_node'), '--ros-args', '-r', '__ns:=/mw3',
                             '--params-file', str(ROOT / 'config' / 'monowheel.yaml'),
                             '-p', 'real_time_factor:=0.5', '-p', 'wheel_radius:=0.8',
                             '-p', "odom_frame_id:='my_odom'"],
                            env=ros_env(DOMAIN), cwd=ROOT, stderr=subprocess.PIPE, text=True)
    try:
        rtf, radius, frame = probe.get_parameters('/mw3/sim_node', [
            'real_time_factor', 'wheel_radius', 'odom_frame_id'])
        assert (rtf.double_value, radius.double_value) == (0.5, 0.8)
        assert frame.string_value == 'my_odom'  # a quoted YAML string, as rcl reads it
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=TIMEOUT)
        probe.close()
    assert proc.returncode == 0, err


def test_the_controller_refuses_a_file_that_gives_it_nothing(tmp_path: Path) -> None:
    path = write(tmp_path, 'v.yaml', ROOT_SECTION)  # a section for sim_node only
    done = run('controller_node', '--params-file', str(path))
    assert done.returncode == 2
    assert re.search(r'\[FATAL\] \[controller_node\]: .*v\.yaml: no section for node '
                     r'/controller_node \(sections: sim_node:\)', one_line(done.stderr))


def test_the_generated_vehicle_file_gives_the_controller_the_same_vehicle(tmp_path: Path
                                                                          ) -> None:
    path = write(tmp_path, 'v.yaml', VEHICLE_09)
    probe = Probe(DOMAIN)
    proc = subprocess.Popen([script('controller_node'), '--ros-args', '-r', '__ns:=/mw2',
                             '--params-file', str(path)], env=ros_env(DOMAIN), cwd=ROOT,
                            stderr=subprocess.PIPE, text=True)
    try:
        (radius,) = probe.get_parameters('/mw2/controller_node', ['wheel_radius'])
        assert radius.double_value == 0.9
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=TIMEOUT)
        probe.close()
    assert proc.returncode == 0, err


def test_a_namespaced_node_reads_the_generated_file_of_a_non_default_vehicle(
        tmp_path: Path) -> None:
    path = write(tmp_path, 'mine.yaml', VEHICLE_09)
    probe = Probe(DOMAIN)
    proc = subprocess.Popen([script('sim_node'), '--ros-args', '-r', '__ns:=/mw1',
                             '--params-file', str(path), '-p', 'max_engine_power:=6e3'],
                            env=ros_env(DOMAIN), stderr=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        probe.subscribe('/mw1/odom', Odometry)
        odom = probe.wait_for('/mw1/odom')
        assert odom.pose.pose.position.z == 0.9  # the file's wheel radius, not the default
        (power,) = probe.get_parameters('/mw1/sim_node', ['max_engine_power'])
        assert power.double_value == 6000.0  # 6e3 is a double for rcl and for us
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=TIMEOUT)
        probe.close()
    assert proc.returncode == 0
    assert 'Traceback' not in err


def test_the_tools_read_the_same_file_the_same_way(tmp_path: Path) -> None:
    text = VEHICLE_09.replace('6000.0              ', '6e3                 ')
    path = write(tmp_path, 'mine.yaml', text)
    out = tmp_path / 'run.csv'
    assert simulate.main(['--params', str(path), '--node-name', '/mw1/sim_node',
                          '--duration', '0.01', '--out', str(out)]) == 0
    root = write(tmp_path, 'root.yaml', ROOT_SECTION)
    assert simulate.main(['--params', str(root), '--node-name', '/mw1/sim_node']) == 2


LOST = 'the signal was lost'


def _interrupted_after(delay: float) -> tuple[int, str]:
    proc = subprocess.Popen([script('sim_node')], env=ros_env(DOMAIN), cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=20.0)
    except subprocess.TimeoutExpired:
        # The ROS wheels' bootstrapper re-executes Python from a .pth hook: a SIGINT that
        # arrives just before its exec is dropped with the old image, and the node runs on.
        proc.kill()
        _, err = proc.communicate(timeout=TIMEOUT)
        return proc.returncode, f'{LOST}\n{err}'
    return proc.returncode, err


def _in_python_start_up(err: str) -> bool:
    # Python's own start-up, before the script's first line: the site module runs the .pth
    # hooks (the editable install's finder, the ROS wheels' bootstrapper). Not our code.
    lines = err.splitlines()
    return err.startswith(LOST) or (
        'Traceback (most recent call last):' in lines[:3]
        and any('File "<frozen site>"' in line for line in lines[:6]))


@pytest.mark.parametrize('delay', [0.15, 0.25, 0.35, 0.5, 0.75, 1.0, 1.5])
def test_ctrl_c_at_any_moment_of_start_up_is_quiet(delay: float) -> None:
    status, err = _interrupted_after(delay)
    tries = 1
    while _in_python_start_up(err) and tries < 5:
        # On a loaded machine the interpreter's start-up can outlast the delay: try later.
        delay += 0.2
        status, err = _interrupted_after(delay)
        tries += 1
    assert status == 0, err
    assert 'Traceback' not in err and 'KeyboardInterrupt' not in err, err


def test_every_console_script_enters_through_the_launcher() -> None:
    import importlib.metadata as md

    eps = {ep.name: ep.value for ep in
           md.distribution('monowheel_sim').entry_points.select(group='console_scripts')}
    assert set(ENTRY_POINTS) <= set(eps)
    for name in ENTRY_POINTS:
        assert eps[name] == f'monowheel_sim.launcher:{name}'
        module, function, _ = ENTRY_POINTS[name]
        assert callable(getattr(__import__(module, fromlist=[function]), function))
