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
    ros2 launch monowheel_sim sim.launch.py namespace:=mw1 fleet:='/mw2=b.yaml /mw3=c.yaml'

Arguments (``ros2 launch monowheel_sim sim.launch.py --show-args`` lists them):

* ``vehicle``: parameter file of sim_node (default: the package's ``config/monowheel.yaml``);
  controller_node gets it too, before its own file, so that a ``/**`` section in it gives both
  nodes the same vehicle.
* ``controller``: parameter file of controller_node (default: ``config/controller.yaml``).
* ``namespace``: namespace of every node and topic (``/clock`` stays global); ``/tf`` is
  remapped to ``tf`` inside a non-empty namespace, so two vehicles do not mix their frames.
* ``fleet`` (default empty): more vehicles in the world, ``NAMESPACE=FILE`` entries separated by
  spaces or commas. sim_node simulates them with its own (its parameter ``vehicles``; one
  world, one ``/clock``); each gets a controller_node in its namespace (its vehicle file, then
  ``controller``) and, with ``description``, a robot_state_publisher with its URDF, ``/tf``
  remapped to ``tf`` there.
* ``use_sim_time`` (default true): the nodes other than sim_node follow ``/clock``, which
  sim_node publishes (sim_node owns time and stamps everything with sim time itself).
* ``teleop`` (default false): also start teleop_node. It needs a terminal: without one it exits,
  and the launch with it; run it with ``ros2 run monowheel_sim teleop_node`` in a terminal of
  its own instead.
* ``record`` (default false): ``ros2 bag record`` every topic into ``bag_path``.
* ``description`` (default true): robot_state_publisher with the URDF of the vehicle file
  ``vehicle`` (rendered at launch time: the simulated vehicle's masses, inertias and radii).
* ``rviz`` (default false): RViz with ``rviz/monowheel.rviz``.

robot_state_publisher, RViz and ``ros2 bag`` come from other packages: each starts only where the
ament index (``AMENT_PREFIX_PATH``) has it, as launch_ros would find it; elsewhere (the PyPI
install path has none of them) one line says why it is skipped. The loop ends as a whole: when
any process it started exits, the launch ends and stops the others; a failure (e.g. sim_node's
status 2 for an invalid parameter) ends it with one error line naming the process and its status,
and exit status 1. A ``vehicle`` or ``controller`` file that does not exist, or a switch that is
not true or false, stops the launch with one line before anything starts.

Every process it starts gets Fast DDS bound to loopback (the package's
``config/fastdds_localhost.xml``, docs/security.md); an inherited setting that would reach other
hosts (``ROS_STATIC_PEERS``, another range or Fast DDS profile, ...) stops the launch with one
line before anything starts, unless ``MONOWHEEL_ALLOW_NETWORK=1``. Give it a ``ROS_DOMAIN_ID``
of its own.
"""

from __future__ import annotations

import os
from pathlib import Path
import shutil

from ament_index_python.packages import (
    PackageNotFoundError,
    get_package_prefix,
    get_package_share_directory,
)
from launch import Action, LaunchContext, LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    ExecuteProcess,
    GroupAction,
    LogInfo,
    OpaqueFunction,
    Shutdown,
)
from launch.conditions import IfCondition
from launch.events.process import ProcessExited
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node, PushRosNamespace, SetRemap

from monowheel_sim.config import load_vehicle
from monowheel_sim.config.description import render_urdf
from monowheel_sim.config.world import fleet
from monowheel_sim.model import ParameterError
from monowheel_sim.ros_environment import apply_checked_environment

PACKAGE = 'monowheel_sim'

#: (name, default, description) of every launch argument; defaults naming files are filled in
#: from the package's share directory by generate_launch_description().
ARGUMENTS = (
    ('vehicle', None, 'sim_node parameter file (vehicle and node parameters)'),
    ('controller', None, 'controller_node parameter file'),
    ('namespace', '', 'namespace of every node and topic (/clock stays global)'),
    ('fleet', '', 'more vehicles: NAMESPACE=FILE entries separated by spaces or commas, each '
     'with its controller (and state publisher)'),
    ('use_sim_time', 'true', 'nodes other than sim_node follow /clock (true or false)'),
    ('teleop', 'false', 'start teleop_node (needs a terminal)'),
    ('record', 'false', 'record every topic with ros2 bag record'),
    ('bag_path', 'monowheel_bag', 'output folder of ros2 bag record (must not exist)'),
    ('description', 'true', 'start robot_state_publisher with the URDF of the vehicle file'),
    ('rviz', 'false', 'start RViz with rviz/monowheel.rviz'),
)

#: Executables of this package that the launch file starts (test/test_launch.py checks them).
EXECUTABLES = ('sim_node', 'controller_node', 'teleop_node')

#: Launch arguments checked before anything starts: parameter files that must exist, switches
#: (conditions: launch takes true, false, 1 or 0 in any case) and use_sim_time (a bool parameter).
FILE_ARGUMENTS = ('vehicle', 'controller')
SWITCH_ARGUMENTS = ('teleop', 'record', 'description', 'rviz')


def unavailable(package: str, executable: str) -> str | None:
    """Say why ``executable`` of ``package`` cannot be started here; None if it can.

    The executable is looked up as launch_ros's ``Node`` looks it up: the package's prefix in
    the ament index, then an executable file of that name in ``<prefix>/lib/<package>``.
    """
    try:
        prefix = get_package_prefix(package)
    except (PackageNotFoundError, ValueError):
        return f"package '{package}' not found in the ament index (AMENT_PREFIX_PATH)"
    libexec = os.path.join(prefix, 'lib', package)
    if shutil.which(executable, path=libexec) is None:
        return f"package '{package}' has no executable '{executable}' in {libexec}"
    return None


def ros2_bag_unavailable() -> str | None:
    """Say why ``ros2 bag record`` cannot run here; None if it can."""
    if shutil.which('ros2') is None:
        return "no 'ros2' command on PATH"
    try:
        get_package_prefix('ros2bag')
    except (PackageNotFoundError, ValueError):
        return "package 'ros2bag' not found in the ament index (AMENT_PREFIX_PATH)"
    return None


def vehicle_urdf(context: LaunchContext, path: str | None = None,
                 namespace: str | None = None) -> str:
    """Return the URDF of the vehicle file ``vehicle``, read as sim_node in ``namespace`` reads it.

    The masses, inertias and radii are the simulated vehicle's (rcl's rules, the same sections),
    so RViz shows the vehicle that is simulated. A file that gives sim_node no valid vehicle
    ends the launch with one line (sim_node would refuse it too). ``path`` and ``namespace``
    (default: the arguments ``vehicle`` and ``namespace``) name a vehicle of the fleet.
    """
    if path is None:
        path = LaunchConfiguration('vehicle').perform(context)
    if namespace is None:
        namespace = LaunchConfiguration('namespace').perform(context)
    node = '/' + '/'.join(part for part in (namespace.strip('/'), 'sim_node') if part)
    try:
        params = load_vehicle(path, node)
    except ParameterError as exc:  # its message names the file and the parameter
        raise RuntimeError(str(exc)) from None
    return render_urdf(params, source=path)


def fleet_of(context: LaunchContext) -> tuple[tuple[str, str], ...]:
    """Return the ``(namespace, file)`` entries of the argument ``fleet``, checked.

    Raises RuntimeError (the launch ends with its one line) for an entry that is not
    ``NAMESPACE=FILE`` or whose file does not exist.
    """
    text = LaunchConfiguration('fleet').perform(context)
    entries = tuple(e for e in text.replace(',', ' ').split() if e)
    try:
        pairs = fleet(entries)
    except ParameterError as exc:
        raise RuntimeError(f'fleet:={text!r}: {exc}') from None
    for _, path in pairs:
        if not os.path.isfile(path):
            msg = f'fleet:={text!r}: {path!r} is not a file'
            raise RuntimeError(msg)
    return pairs


def check_arguments(context: LaunchContext) -> None:
    """Stop the launch before any node starts if an argument is wrong, naming it.

    Found later, while the nodes are being started, the same mistake would raise inside launch
    and leave the nodes started before it running (launch's shutdown misses a process still
    being spawned); launch_ros would start a node without a parameter file that is missing.
    With ``description`` on, the vehicle file is read here too (:func:`vehicle_urdf`), before
    the robot description is built from it.
    """
    for name in FILE_ARGUMENTS:
        path = LaunchConfiguration(name).perform(context)
        if not os.path.isfile(path):
            msg = f'{name}:={path!r} is not a file'
            raise RuntimeError(msg)
    for name, valid in [*((n, ('true', 'false', '1', '0')) for n in SWITCH_ARGUMENTS),
                        ('use_sim_time', ('true', 'false'))]:
        value = LaunchConfiguration(name).perform(context)
        if value.strip().lower() not in valid:
            msg = f'{name}:={value!r} must be true or false'
            raise RuntimeError(msg)
    pairs = fleet_of(context)
    if LaunchConfiguration('description').perform(context).strip().lower() in ('true', '1'):
        vehicle_urdf(context)  # a file that gives sim_node no vehicle ends the launch here
        for ns, path in pairs:
            vehicle_urdf(context, path, ns)


def loopback_only(context: LaunchContext) -> None:
    """Give every process launched after this action loopback-only DDS (docs/security.md).

    Raises ``NetworkSettingError`` (launch ends with its one line) for an inherited setting
    that would reach further, unless ``MONOWHEEL_ALLOW_NETWORK=1``.
    """
    share = Path(get_package_share_directory(PACKAGE))
    apply_checked_environment('sim.launch.py', context.environment,
                              profile=share / 'config' / 'fastdds_localhost.xml')


def end_launch(event: ProcessExited, context: LaunchContext) -> list[Action] | None:
    """``on_exit`` of every process: the launch ends with it, so that none is left alone.

    A non-zero status ends the launch with one error line and exit status 1 (launch reports an
    exception raised here so); a normal end (RViz closed) ends it quietly. Nothing to do while
    the launch is ending anyway (Ctrl-C, or another process ended it).
    """
    if context.is_shutdown:
        return None
    if event.returncode != 0:
        msg = f'{event.process_name} exited with status {event.returncode}: ending the launch'
        raise RuntimeError(msg)
    return [Shutdown(reason=f'{event.process_name} exited')]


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

    def optional(argument: str, what: str, start: Action, why: str | None) -> Action:
        """``start`` (``what``, on ``argument``:=true), or if it cannot run, a line saying why."""
        if why is None:
            return start
        return LogInfo(msg=f'{argument}:=true, but {what} is not started: {why}',
                       condition=IfCondition(cfg[argument]))

    def state_publisher_of_the_vehicle(context: LaunchContext) -> list[Action]:
        """robot_state_publisher with the URDF of the vehicle in ``vehicle`` (at launch time)."""
        return [Node(
            package='robot_state_publisher', executable='robot_state_publisher',
            name='robot_state_publisher', output='screen',
            parameters=[{'robot_description': vehicle_urdf(context)}, sim_time],
            condition=IfCondition(cfg['description']), on_exit=end_launch)]

    state_publisher = OpaqueFunction(function=state_publisher_of_the_vehicle)

    def sim_node_of_the_world(context: LaunchContext) -> list[Action]:
        """sim_node with the vehicle file, and the fleet's vehicles as its ``vehicles``."""
        pairs = fleet_of(context)
        vehicles = [{'vehicles': [f'{ns}={path}' for ns, path in pairs]}] if pairs else []
        return [Node(package=PACKAGE, executable='sim_node', name='sim_node', output='screen',
                     parameters=[cfg['vehicle'], *vehicles], on_exit=end_launch)]

    def controllers_of_the_fleet(context: LaunchContext) -> list[Action]:
        """Per vehicle of ``fleet``: its controller_node (and state publisher) in its namespace."""
        why = unavailable('robot_state_publisher', 'robot_state_publisher')
        groups: list[Action] = []
        for ns, path in fleet_of(context):
            actions: list[Action] = [
                PushRosNamespace(ns), SetRemap('/tf', 'tf'), SetRemap('/tf_static', 'tf_static'),
                Node(package=PACKAGE, executable='controller_node', name='controller_node',
                     output='screen', parameters=[path, cfg['controller'], sim_time],
                     on_exit=end_launch)]
            if why is None:
                actions.append(Node(
                    package='robot_state_publisher', executable='robot_state_publisher',
                    name='robot_state_publisher', output='screen',
                    parameters=[{'robot_description': vehicle_urdf(context, path, ns)},
                                sim_time],
                    condition=IfCondition(cfg['description']), on_exit=end_launch))
            groups.append(GroupAction(actions))
        return groups
    rviz = Node(
        package='rviz2', executable='rviz2', name='rviz2', output='screen',
        arguments=['-d', str(share / 'rviz' / 'monowheel.rviz')], parameters=[sim_time],
        condition=IfCondition(cfg['rviz']), on_exit=end_launch)
    nodes = GroupAction([
        PushRosNamespace(cfg['namespace'], condition=IfCondition(namespaced)),
        SetRemap('/tf', 'tf', condition=IfCondition(namespaced)),
        SetRemap('/tf_static', 'tf_static', condition=IfCondition(namespaced)),
        OpaqueFunction(function=sim_node_of_the_world),
        # The vehicle file too, before the controller's own: a /** section in it gives the
        # controller the simulated vehicle (its feed-forward and supervisor use the model).
        Node(package=PACKAGE, executable='controller_node', name='controller_node',
             output='screen', parameters=[cfg['vehicle'], cfg['controller'], sim_time],
             on_exit=end_launch),
        Node(package=PACKAGE, executable='teleop_node', name='teleop_node', output='screen',
             emulate_tty=True, parameters=[sim_time], condition=IfCondition(cfg['teleop']),
             on_exit=end_launch),
        optional('description', 'robot_state_publisher', state_publisher,
                 unavailable('robot_state_publisher', 'robot_state_publisher')),
        optional('rviz', 'RViz', rviz, unavailable('rviz2', 'rviz2')),
    ])
    record = ExecuteProcess(
        cmd=['ros2', 'bag', 'record', '--all', '--output', cfg['bag_path'],
             '--use-sim-time'],
        name='ros2_bag_record', output='screen', condition=IfCondition(cfg['record']),
        on_exit=end_launch)
    return LaunchDescription([
        *args,
        OpaqueFunction(function=check_arguments),
        OpaqueFunction(function=loopback_only),
        nodes,
        OpaqueFunction(function=controllers_of_the_fleet),
        optional('record', 'ros2 bag record', record, ros2_bag_unavailable()),
    ])
