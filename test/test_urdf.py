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
"""urdf/monowheel.urdf: the joints sim_node publishes, and the default vehicle's masses/inertias.

The URDF is generated (``python -m monowheel_sim.tools.generate``, checked current by
test_model_params / the generate --check test); these tests read the file itself and compare
it with ``config/monowheel.yaml`` and the PARAMETER_SPECS defaults, so a stale or hand-edited
file fails here too.
"""

import math
from pathlib import Path
import xml.etree.ElementTree as ET

import pytest

from monowheel_sim.config import load_parameter_file
from monowheel_sim.config.description import drive_effort_limit, drive_velocity_limit, render_urdf
from monowheel_sim.model import PARAMETER_SPECS, MonowheelModel, MonowheelParams

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / 'urdf' / 'monowheel.urdf'
# As in joint_states (monowheel_sim.nodes.interfaces), written out here on purpose.
JOINT_NAMES = ('frame_joint', 'wheel_joint', 'drive_joint')


@pytest.fixture(scope='module')
def robot() -> ET.Element:
    return ET.parse(URDF).getroot()


@pytest.fixture(scope='module')
def vehicle() -> dict:
    return load_parameter_file(ROOT / 'config' / 'monowheel.yaml', '/sim_node')


def floats(text: str) -> list[float]:
    return [float(v) for v in text.split()]


def link(robot: ET.Element, name: str) -> ET.Element:
    found = robot.find(f"link[@name='{name}']")
    assert found is not None, f'URDF has no link {name!r}'
    return found


def joint(robot: ET.Element, name: str) -> ET.Element:
    found = robot.find(f"joint[@name='{name}']")
    assert found is not None, f'URDF has no joint {name!r}'
    return found


def test_file_is_the_generated_description_of_the_default_vehicle():
    assert URDF.read_text(encoding='utf-8') == render_urdf(), (
        'urdf/monowheel.urdf is stale: run python -m monowheel_sim.tools.generate')


def test_config_defaults_are_the_parameter_specs(vehicle):
    # The URDF is generated from the PARAMETER_SPECS defaults; the file sim_node reads by
    # default must describe the same vehicle.
    for spec in PARAMETER_SPECS:
        assert vehicle[spec.name] == pytest.approx(spec.default), spec.name


def test_tree_is_base_link_with_continuous_joints_about_y(robot):
    links = {el.get('name') for el in robot.findall('link')}
    assert links == {'base_link', 'wheel', 'frame', 'drive'}
    joints = {el.get('name'): el for el in robot.findall('joint')}
    assert set(joints) == set(JOINT_NAMES)
    # theta2 and theta1 absolute, from base_link; the drive (theta2 - theta1) from the frame,
    # so that its child turns with the wheel: theta1 + (theta2 - theta1).
    for name, parent, child in (('wheel_joint', 'base_link', 'wheel'),
                                ('frame_joint', 'base_link', 'frame'),
                                ('drive_joint', 'frame', 'drive')):
        j = joints[name]
        assert j.get('type') == 'continuous', name
        assert j.find('parent').get('link') == parent, name
        assert j.find('child').get('link') == child, name
        # Positive joint angle = rotation about +y = forward rolling (theta2 > 0 moves +x).
        assert floats(j.find('axis').get('xyz')) == [0.0, 1.0, 0.0], name
        # Every joint sits at the wheel centre, which base_link is.
        assert floats(j.find('origin').get('xyz')) == [0.0, 0.0, 0.0], name
        assert floats(j.find('origin').get('rpy')) == [0.0, 0.0, 0.0], name


def test_base_link_has_no_inertia(robot):
    # KDL (robot_state_publisher) warns about an inertial root link; base_link is a frame only.
    assert link(robot, 'base_link').find('inertial') is None


def test_wheel_mass_and_inertia_are_the_default_vehicle(robot, vehicle):
    inertial = link(robot, 'wheel').find('inertial')
    assert float(inertial.find('mass').get('value')) == pytest.approx(vehicle['wheel_mass'])
    assert floats(inertial.find('origin').get('xyz')) == [0.0, 0.0, 0.0]
    inertia = inertial.find('inertia').attrib
    assert float(inertia['iyy']) == pytest.approx(vehicle['wheel_inertia'])
    for off in ('ixy', 'ixz', 'iyz'):
        assert float(inertia[off]) == 0.0


def test_frame_mass_cog_and_inertia_are_the_default_vehicle(robot, vehicle):
    inertial = link(robot, 'frame').find('inertial')
    assert float(inertial.find('mass').get('value')) == pytest.approx(vehicle['body_mass'])
    rho1, alpha = vehicle['body_cog_distance'], vehicle['body_cog_angle']
    # G1 = O + rho1 (cos(alpha + theta1), 0, -sin(alpha + theta1)) (docs/model.md): at
    # theta1 = 0 in the frame's axes; for the default alpha = pi/2, straight below O.
    x, y, z = floats(inertial.find('origin').get('xyz'))
    assert (x, y, z) == pytest.approx((rho1 * math.cos(alpha), 0.0, -rho1 * math.sin(alpha)),
                                      abs=1e-9)
    inertia = inertial.find('inertia').attrib
    assert float(inertia['iyy']) == pytest.approx(vehicle['body_inertia'])


@pytest.mark.parametrize('name', ['wheel', 'frame'])
def test_inertia_tensors_are_physical(robot, name):
    attrs = link(robot, name).find('inertial/inertia').attrib
    ixx, iyy, izz = (float(attrs[k]) for k in ('ixx', 'iyy', 'izz'))
    assert min(ixx, iyy, izz) > 0.0
    # Triangle inequalities of principal moments (Gazebo and URDF checkers reject others).
    assert ixx + iyy >= izz and iyy + izz >= ixx and izz + ixx >= iyy


def test_rotation_sense_of_the_joint_axis_rolls_forward():
    # A rotation by +a about +y maps the contact point (0, 0, -R) to (-R sin a, 0, -R cos a):
    # it moves backwards relative to the centre, so rolling without slip moves the centre
    # forward, by R a: the sign of odom (x = R theta2) and of joint_states agree.
    R, a = 0.75, 0.1
    contact = (0.0, 0.0, -R)
    rx = math.cos(a) * contact[0] + math.sin(a) * contact[2]
    assert rx == pytest.approx(-R * math.sin(a))
    assert rx < 0.0


def test_visuals_are_primitives(robot):
    for name in ('wheel', 'frame'):
        visuals = link(robot, name).findall('visual')
        assert visuals, f'{name} has no visual: RViz would show nothing'
        for v in visuals:
            shapes = [child.tag for child in v.find('geometry')]
            assert shapes and set(shapes) <= {'box', 'cylinder', 'sphere'}, shapes
    tyre = link(robot, 'wheel').find("visual[@name='tyre']/geometry/cylinder")
    assert float(tyre.get('radius')) == pytest.approx(MonowheelParams().wheel_radius)


def test_render_follows_the_parameters():
    p = MonowheelParams(wheel_mass=40.0, body_cog_angle=1.2)
    robot = ET.fromstring(render_urdf(p))
    assert float(robot.find("link[@name='wheel']/inertial/mass").get('value')) == 40.0
    x, _, z = floats(robot.find("link[@name='frame']/inertial/origin").get('xyz'))
    assert math.atan2(-z, x) == pytest.approx(1.2)


def test_the_drive_is_the_actuated_joint_with_the_drivetrains_limits(robot):
    p = MonowheelParams()
    limit = joint(robot, 'drive_joint').find('limit')
    assert float(limit.get('effort')) == pytest.approx(drive_effort_limit(p), rel=1e-11)
    assert float(limit.get('velocity')) == pytest.approx(drive_velocity_limit(p), rel=1e-11)
    for name in ('wheel_joint', 'frame_joint'):  # free joints: no actuator, no limit
        assert joint(robot, name).find('limit') is None
    assert link(robot, 'drive').find('inertial') is None  # the mass is the wheel's
    assert link(robot, 'drive').find('visual') is None


def test_drive_effort_limit_bounds_the_drivetrain_couple_and_is_reached():
    # The model's own couple at the wheel, over states and requests in and beyond the
    # envelope, drive and overrun, forward and back: never above the URDF's bound.
    p = MonowheelParams()
    model = MonowheelModel(p)
    limit = drive_effort_limit(p)
    highest = 0.0
    for w in (-12.0, -3.0, -0.2, 0.0, 0.2, 3.0, 12.0):  # wheel rate [rad/s], frame at rest
        for request in (-40.0, -10.0, -3.0, 0.0, 3.0, 10.0, 40.0):  # engine couple [N m]
            couple = abs(model.evaluate((0.0, 0.0, 0.0, w), request, 0.0).drive_couple)
            assert couple <= limit * (1 + 1e-12), (w, request, couple)
            highest = max(highest, couple)
    # Engine braking at full couple while rolling forward (overrun, divided by eta).
    assert highest == pytest.approx(limit, rel=1e-12)


def test_ros2_control_names_the_urdfs_joints_and_the_vehicles_limits(robot):
    p = MonowheelParams()
    block, = robot.findall('ros2_control')
    assert block.get('type') == 'system'
    assert block.find('hardware/plugin').text == 'mock_components/GenericSystem'
    joints = {el.get('name'): el for el in block.findall('joint')}
    assert set(joints) == set(JOINT_NAMES)  # each a joint of the tree, each in joint_states
    for name, el in joints.items():
        states = [i.get('name') for i in el.findall('state_interface')]
        assert states == ['position', 'velocity', 'effort'], name
        commands = el.findall('command_interface')
        assert len(commands) == (name == 'drive_joint'), name
    command, = joints['drive_joint'].findall('command_interface')
    assert command.get('name') == 'effort'
    bounds = {el.get('name'): float(el.text) for el in command.findall('param')}
    assert bounds == pytest.approx({'min': -drive_effort_limit(p), 'max': drive_effort_limit(p)},
                                   rel=1e-11)
    brake, = block.findall('gpio')
    assert brake.get('name') == 'brake'
    command, = brake.findall('command_interface')
    bounds = {el.get('name'): float(el.text) for el in command.findall('param')}
    assert bounds == {'min': 0.0, 'max': p.max_brake_torque}


def test_ros2_control_limits_follow_the_vehicle():
    p = MonowheelParams(max_engine_torque=20.0, max_brake_torque=300.0)
    robot = ET.fromstring(render_urdf(p))
    effort = float(robot.find("joint[@name='drive_joint']/limit").get('effort'))
    assert effort == pytest.approx(20.0 * p.engine_ratio / p.drivetrain_efficiency)
    brake_max = robot.find("ros2_control/gpio/command_interface/param[@name='max']")
    assert float(brake_max.text) == 300.0
