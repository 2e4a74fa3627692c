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
"""Launch the monowheel closed loop: sim_node + controller_node (+ teleop, state publisher, RViz).

    ros2 launch monowheel_sim sim.launch.py
    ros2 launch monowheel_sim sim.launch.py namespace:=mw1 vehicle:=/path/to/my_vehicle.yaml
    ros2 launch monowheel_sim sim.launch.py record:=true rviz:=true

Arguments (``ros2 launch monowheel_sim sim.launch.py --show-args`` lists them):

* ``vehicle``: parameter file of sim_node (default: the package's ``config/monowheel.yaml``).
* ``controller``: parameter file of controller_node (default: ``config/controller.yaml``).
* ``namespace``: namespace of every node and topic (``/clock`` stays global); ``/tf`` is
  remapped to ``tf`` inside a non-empty namespace, so two vehicles do not mix their frames.
* ``use_sim_time`` (default true): the nodes other than sim_node follow ``/clock``, which
  sim_node publishes (sim_node owns time and stamps everything with sim time itself).
* ``teleop`` (default false): also start teleop_node (it needs a terminal: run it with
  ``ros2 run monowheel_sim teleop_node`` in a terminal of its own instead, if launch has none).
* ``record`` (default false): ``ros2 bag record`` every topic into ``bag_path``.
* ``description`` (default true): robot_state_publisher with ``urdf/monowheel.urdf``.
* ``rviz`` (default false): RViz with ``rviz/monowheel.rviz``.

Everything that starts ROS 2 should run with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a
``ROS_DOMAIN_ID`` of its own unless you mean to talk to other hosts.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, GroupAction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node, PushRosNamespace, SetRemap

PACKAGE = 'monowheel_sim'

#: (name, default, description) of every launch argument; defaults naming files are filled in
#: from the package's share directory by generate_launch_description().
ARGUMENTS = (
    ('vehicle', None, 'sim_node parameter file (vehicle and node parameters)'),
    ('controller', None, 'controller_node parameter file'),
    ('namespace', '', 'namespace of every node and topic (/clock stays global)'),
    ('use_sim_time', 'true', 'nodes other than sim_node follow /clock (true or false)'),
    ('teleop', 'false', 'start teleop_node (needs a terminal)'),
    ('record', 'false', 'record every topic with ros2 bag record'),
    ('bag_path', 'monowheel_bag', 'output folder of ros2 bag record (must not exist)'),
    ('description', 'true', 'start robot_state_publisher with urdf/monowheel.urdf'),
    ('rviz', 'false', 'start RViz with rviz/monowheel.rviz'),
)

#: Executables of this package that the launch file starts (test/test_launch.py checks them).
EXECUTABLES = ('sim_node', 'controller_node', 'teleop_node')


def generate_launch_description() -> LaunchDescription:
    """Return the launch description (the entry point of ``ros2 launch``)."""
    share = Path(get_package_share_directory(PACKAGE))
    defaults = {
        'vehicle': str(share / 'config' / 'monowheel.yaml'),
        'controller': str(share / 'config' / 'controller.yaml'),
    }
    args = [DeclareLaunchArgument(name, default_value=defaults.get(name, default),
                                  description=description)
            for name, default, description in ARGUMENTS]
    cfg = {name: LaunchConfiguration(name) for name, _, _ in ARGUMENTS}
    sim_time = {'use_sim_time': cfg['use_sim_time']}
    namespaced = PythonExpression(["'", cfg['namespace'], "' != ''"])
    urdf = (share / 'urdf' / 'monowheel.urdf').read_text(encoding='utf-8')

    nodes = GroupAction([
        PushRosNamespace(cfg['namespace'], condition=IfCondition(namespaced)),
        SetRemap('/tf', 'tf', condition=IfCondition(namespaced)),
        SetRemap('/tf_static', 'tf_static', condition=IfCondition(namespaced)),
        Node(package=PACKAGE, executable='sim_node', name='sim_node', output='screen',
             parameters=[cfg['vehicle']]),
        Node(package=PACKAGE, executable='controller_node', name='controller_node',
             output='screen', parameters=[cfg['controller'], sim_time]),
        Node(package=PACKAGE, executable='teleop_node', name='teleop_node', output='screen',
             emulate_tty=True, parameters=[sim_time], condition=IfCondition(cfg['teleop'])),
        Node(package='robot_state_publisher', executable='robot_state_publisher',
             name='robot_state_publisher', output='screen',
             parameters=[{'robot_description': urdf}, sim_time],
             condition=IfCondition(cfg['description'])),
        Node(package='rviz2', executable='rviz2', name='rviz2', output='screen',
             arguments=['-d', str(share / 'rviz' / 'monowheel.rviz')],
             parameters=[sim_time], condition=IfCondition(cfg['rviz'])),
    ])
    record = ExecuteProcess(
        cmd=['ros2', 'bag', 'record', '--all', '--output', cfg['bag_path'],
             '--use-sim-time'],
        output='screen', condition=IfCondition(cfg['record']))
    return LaunchDescription([*args, nodes, record])
