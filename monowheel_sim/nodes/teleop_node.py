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
"""``teleop_node``: drive the monowheel from the keyboard, in the style of teleop_twist_keyboard.

``ros2 run monowheel_sim teleop_node`` in a terminal (with ``controller_node`` and ``sim_node``
running). Keys:

======  =========================================  ==========================================
key     ``mode:=speed`` (default, closed loop)     ``mode:=torque`` (open loop, the paper's)
======  =========================================  ==========================================
w / ^   set-point + speed_step [m/s]               engine couple + torque_step [N m]
s / v   set-point - speed_step [m/s]               engine couple - torque_step [N m]
b       brake: set-point 0 at once                 brake couple + brake_step [N m], engine 0
space   stop: set-point 0                          engine and brake couple 0
q, ^C   quit (sends zero first)                    quit (sends zero first)
======  =========================================  ==========================================

In speed mode it publishes ``cmd_vel`` (geometry_msgs/Twist, linear.x [m/s]); in torque mode
``cmd_torque`` (Ce [N m], forward positive) and ``cmd_brake`` (Cb >= 0 [N m]) directly, which
bypasses the controller and its rider-safety supervisor. Commands repeat at ``rate_hz`` (wall
time) so that the receivers' timeouts do not fire. The status line shows the command and the
vehicle's speed and frame angle from ``joint_states``.

The terminal is put in raw mode by :class:`RawTerminal` and always restored (on quit, Ctrl-C,
SIGTERM or an error); when stdin is not a terminal the node explains that and exits with 1.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import os
import select
import signal
import sys
import termios
import tty
from types import FrameType, TracebackType
from typing import Any, TextIO

from geometry_msgs.msg import Twist
from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from ..config import Option, parameters_for_node, read_parameter_files
from ..config.teleop import TeleopOptions
from ..model import ParameterError
from .interfaces import QOS_COMMAND, QOS_STATE, joint_state
from .runner import StartupError, check_overrides, init_rclpy, parameter_files

__all__ = ['KEYS_HELP', 'RawTerminal', 'TeleopCommand', 'TeleopNode', 'main']

KEYS_HELP = ('w/up: faster  s/down: slower  b: brake  space: stop  q: quit')
_ARROWS = {'\x1b[A': 'w', '\x1b[B': 's'}
#: [s, wall] at most this long the exit waits for the zero command to be acknowledged (it is
#: sent within milliseconds; waiting for the 3 s heartbeat's acknowledgement would stall quit).
EXIT_FLUSH_TIMEOUT_S = 0.5


class RawTerminal:
    """The terminal on ``fd`` in raw mode for the ``with`` block; restored however it ends."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self._saved: list[Any] | None = None
        self._pending = ''

    def __enter__(self) -> RawTerminal:
        self._saved = termios.tcgetattr(self.fd)
        tty.setraw(self.fd)
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.restore()

    def restore(self) -> None:
        """Put the saved terminal attributes back (idempotent)."""
        if self._saved is not None:
            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
            self._saved = None

    def read_key(self, timeout: float) -> str | None:
        """Return one key (arrow keys as w/s), or None after ``timeout`` [s] without one.

        Keys typed faster than they are read arrive together; they are returned one by one.
        """
        if not self._pending:
            ready, _, _ = select.select([self.fd], [], [], timeout)
            if not ready:
                return None
            data = os.read(self.fd, 64).decode(errors='replace')
            if not data:
                return 'q'  # end of input
            self._pending = data
        for sequence, key in _ARROWS.items():
            if self._pending.startswith(sequence):
                self._pending = self._pending[len(sequence):]
                return key
        key, self._pending = self._pending[0], self._pending[1:]
        return key


@dataclass
class TeleopCommand:
    """What the keys have set: a speed set-point [m/s] or engine/brake couples [N m]."""

    mode: str
    speed_step: float
    torque_step: float
    brake_step: float
    max_speed: float
    setpoint: float = 0.0
    engine_torque: float = 0.0
    brake_torque: float = 0.0

    def apply(self, key: str) -> bool:
        """Apply one key; return False for quit (q, Q, Ctrl-C, Ctrl-D)."""
        if key in ('q', 'Q', '\x03', '\x04'):
            return False
        speed = self.mode == 'speed'
        if key in ('w', 'W'):
            if speed:
                self.setpoint = min(self.setpoint + self.speed_step, self.max_speed)
            else:
                self.engine_torque += self.torque_step
                self.brake_torque = 0.0
        elif key in ('s', 'S'):
            if speed:
                self.setpoint = max(self.setpoint - self.speed_step, -self.max_speed)
            else:
                self.engine_torque -= self.torque_step
        elif key in ('b', 'B'):
            if speed:
                self.setpoint = 0.0
            else:
                self.engine_torque = 0.0
                self.brake_torque += self.brake_step
        elif key == ' ':
            self.zero()
        return True

    def zero(self) -> None:
        """Everything to zero (what the node sends on exit)."""
        self.setpoint = self.engine_torque = self.brake_torque = 0.0

    def describe(self) -> str:
        """Return the command as text, for the status line."""
        if self.mode == 'speed':
            return f'set-point {self.setpoint:+6.2f} m/s'
        return f'Ce {self.engine_torque:+6.2f} N m  Cb {self.brake_torque:6.1f} N m'


class TeleopNode(Node):
    """Publishes the keyboard's command and keeps the latest vehicle state for display."""

    def __init__(self, *, parameter_files: tuple[str, ...] = ()) -> None:
        """Declare and check the parameters; ParameterError names an invalid one.

        ``parameter_files`` are the ``--params-file`` s given: each must give the node
        something, like the other nodes' files.
        """
        super().__init__('teleop_node')
        fqn = self.get_fully_qualified_name()
        for path in parameter_files:
            parameters_for_node(read_parameter_files([path]), path, fqn)

        def param(option: Option) -> Any:
            value: Any = self.declare_parameter(
                option.name, option.default,
                ParameterDescriptor(description=f'[{option.unit}] {option.description}',
                                    additional_constraints=option.rule_text,
                                    read_only=True)).value
            if option.kind == 'double' and isinstance(value, int) and \
                    not isinstance(value, bool):
                value = float(value)
            return option.check(value)

        o = TeleopOptions.from_mapping({d.name: param(d) for d in TeleopOptions.declarations()})
        self.options = o
        self.command = TeleopCommand(o.mode, o.speed_step, o.torque_step, o.brake_step,
                                     o.max_speed)
        self.rate_hz = o.rate_hz
        self.wheel_radius = o.wheel_radius
        self.speed: float | None = None
        self.frame_angle: float | None = None
        self._pub_vel = self.create_publisher(Twist, 'cmd_vel', QOS_COMMAND)
        self._pub_torque = self.create_publisher(Float64, 'cmd_torque', QOS_COMMAND)
        self._pub_brake = self.create_publisher(Float64, 'cmd_brake', QOS_COMMAND)
        self.create_subscription(JointState, 'joint_states', self._on_state, QOS_STATE)

    def _on_state(self, msg: JointState) -> None:
        state = joint_state(msg)
        if state is not None:
            self.frame_angle = state[0]
            self.speed = self.wheel_radius * state[3]

    def flush(self, timeout_s: float) -> None:
        """Wait up to ``timeout_s`` [s, wall] until subscribers acknowledged what was sent.

        The command QoS is reliable, but the middleware sends asynchronously: a writer deleted
        right after ``publish`` can take the zero with it before it left (seen on Jazzy).
        Acknowledgements arrive with the writer's next heartbeat (Fast DDS: every 3 s), so a
        short timeout usually ends unacknowledged, by which time the sample has long been sent.
        A publisher with nothing outstanding (the other mode's) returns at once.
        """
        deadline = Duration(seconds=timeout_s)
        for pub in (self._pub_vel, self._pub_torque, self._pub_brake):
            pub.wait_for_all_acked(deadline)

    def publish(self) -> None:
        """Send the current command."""
        c = self.command
        if c.mode == 'speed':
            twist = Twist()
            twist.linear.x = c.setpoint
            self._pub_vel.publish(twist)
        else:
            self._pub_torque.publish(Float64(data=c.engine_torque))
            self._pub_brake.publish(Float64(data=c.brake_torque))

    def status(self) -> str:
        """One status line: command, speed [m/s], frame angle [deg]."""
        speed = '   n/a' if self.speed is None else f'{self.speed:6.2f}'
        angle = '  n/a' if self.frame_angle is None else \
            f'{math.degrees(self.frame_angle):+6.1f}'
        return f'{self.command.describe()} | speed {speed} m/s | frame {angle} deg'


def _raise_exit(signum: int, frame: FrameType | None) -> None:
    raise SystemExit(0)


def run(node: TeleopNode, executor: SingleThreadedExecutor, term: RawTerminal,
        out: TextIO) -> None:
    """Run the key loop: read keys, publish, redraw, until quit."""
    out.write(f'monowheel teleop ({node.command.mode} mode): {KEYS_HELP}\r\n')
    period = 1.0 / node.rate_hz
    while True:
        executor.spin_once(timeout_sec=0.0)
        key = term.read_key(period)
        if key is not None and not node.command.apply(key):
            return
        node.publish()
        out.write('\r\x1b[K' + node.status())
        out.flush()


def main(args: list[str] | None = None) -> int:
    """Run the teleop; returns 0, 1 when stdin is not a terminal, 2 for a start-up error."""
    if not os.isatty(sys.stdin.fileno()):
        print('teleop_node reads single key presses and needs an interactive terminal, but '
              'stdin is not a terminal (piped, redirected or in a launch file). Run it '
              'directly in a terminal: ros2 run monowheel_sim teleop_node', file=sys.stderr)
        return 1
    argv = list(sys.argv if args is None else args)
    try:
        files = parameter_files(argv)
        read_parameter_files(files)
        check_overrides(argv)
        init_rclpy(argv)
    except (ParameterError, StartupError) as exc:
        print(f'[FATAL] [teleop_node]: {exc}', file=sys.stderr)
        return 2
    node = None
    status = 0
    previous = signal.signal(signal.SIGTERM, _raise_exit)
    try:
        node = TeleopNode(parameter_files=tuple(files))
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        with RawTerminal(sys.stdin.fileno()) as term:
            run(node, executor, term, sys.stdout)
    except (KeyboardInterrupt, ExternalShutdownException, SystemExit):
        pass
    except ParameterError as exc:
        print(f'[FATAL] [teleop_node]: invalid parameter: {exc}', file=sys.stderr)
        status = 2
    finally:
        signal.signal(signal.SIGTERM, previous)
        if node is not None:
            node.command.zero()
            if rclpy.ok():
                node.publish()  # the vehicle must not keep the last command
                node.publish()
                node.flush(EXIT_FLUSH_TIMEOUT_S)
            print('\r\nteleop: sent zero, terminal restored', flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
