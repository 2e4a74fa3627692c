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
"""teleop_node through a pseudo-terminal: keys in, cmd_vel out, the terminal restored."""

from __future__ import annotations

from collections.abc import Iterator
import os
from pathlib import Path
import pty
import select
import subprocess
import sys
import termios
import threading

from geometry_msgs.msg import Twist
import pytest
from ros_helpers import ROOT, TIMEOUT, Probe, domain_id_for, ros_env, wait_until

from monowheel_sim.nodes.teleop_node import TeleopCommand

DOMAIN = domain_id_for(__name__)


def test_keys_change_the_command() -> None:
    c = TeleopCommand('speed', 0.5, 0.5, 50.0, 2.0)
    for key in 'www':
        assert c.apply(key)
    assert c.setpoint == 1.5
    c.apply('w')
    c.apply('w')
    assert c.setpoint == 2.0  # max_speed
    c.apply('s')
    assert c.setpoint == 1.5
    c.apply('b')
    assert c.setpoint == 0.0
    assert not c.apply('q') and not c.apply('\x03')
    t = TeleopCommand('torque', 0.5, 0.5, 50.0, 2.0)
    t.apply('w')
    t.apply('b')
    t.apply('b')
    assert (t.engine_torque, t.brake_torque) == (0.0, 100.0)
    t.apply(' ')
    assert (t.engine_torque, t.brake_torque) == (0.0, 0.0)


@pytest.fixture
def probe() -> Iterator[Probe]:
    p = Probe(DOMAIN)
    p.subscribe('/tp/cmd_vel', Twist)
    yield p
    p.close()


class Drain:
    """Read the pty's output in a thread (a full pty buffer would block the node's writes)."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.chunks: list[bytes] = []
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while True:
            try:
                ready, _, _ = select.select([self.fd], [], [], 0.1)
                if ready:
                    data = os.read(self.fd, 65536)
                    if not data:
                        return
                    self.chunks.append(data)
            except OSError:
                return

    @property
    def text(self) -> str:
        return b''.join(self.chunks).decode(errors='replace')


def test_teleop_in_a_pseudo_terminal(probe: Probe, tmp_path: Path) -> None:
    master, slave = pty.openpty()
    before = termios.tcgetattr(slave)
    err = (tmp_path / 'teleop.err').open('wb')
    proc = subprocess.Popen(
        [sys.executable, '-m', 'monowheel_sim.nodes.teleop_node', '--ros-args',
         '-r', '__ns:=/tp'], cwd=ROOT, env=ros_env(DOMAIN), stdin=slave, stdout=slave,
        stderr=err, close_fds=True)
    drain = Drain(master)
    try:
        # Raw mode (no echo, no line buffering) once the node is up.
        wait_until(lambda: not termios.tcgetattr(slave)[3] & termios.ECHO, TIMEOUT,
                   f'terminal in raw mode; stderr: {(tmp_path / "teleop.err").read_text()}')
        probe.wait_for('/tp/cmd_vel')  # it repeats the (zero) command
        os.write(master, b'www')
        probe.wait_for('/tp/cmd_vel', lambda m: m.linear.x == 1.5)
        os.write(master, b'\x1b[B')  # arrow down
        probe.wait_for('/tp/cmd_vel', lambda m: m.linear.x == 1.0)
        probe.clear()
        os.write(master, b'q')
        assert proc.wait(TIMEOUT) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(TIMEOUT)
        err.close()
    # Zero sent on exit, and the terminal is exactly as it was.
    probe.wait_for('/tp/cmd_vel', lambda m: m.linear.x == 0.0)
    assert probe.messages('/tp/cmd_vel')[-1].linear.x == 0.0
    assert termios.tcgetattr(slave) == before
    wait_until(lambda: 'terminal restored' in drain.text, TIMEOUT, 'the goodbye line')
    assert 'set-point  +1.50 m/s' in drain.text  # the status line
    os.close(slave)
    os.close(master)


def test_teleop_explains_itself_without_a_terminal() -> None:
    done = subprocess.run([sys.executable, '-m', 'monowheel_sim.nodes.teleop_node'], cwd=ROOT,
                          env=ros_env(DOMAIN), stdin=subprocess.DEVNULL, capture_output=True,
                          text=True, timeout=TIMEOUT, check=False)
    assert done.returncode == 1
    assert 'stdin is not a terminal' in done.stderr
