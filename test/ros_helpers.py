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
"""Helpers for multi-process rclpy tests: start ``sim_node`` as ``ros2 run`` would, and probe it.

Every test module calls :func:`domain_id_for` with its own name, so modules never see each
other's nodes; the tests run with Fast DDS bound to loopback (:func:`ros_env`; and, through
``scripts/test``, inside a network namespace of their own). Timeouts are generous: the machine
may be slow and shared, and no test asserts on timing.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterable
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time
from typing import Any
import zlib

from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from monowheel_sim.ros_environment import PROFILE_NAME, loopback_environment

ROOT = Path(__file__).resolve().parents[1]
#: Every node of the package publishes its diagnostics here, whatever its namespace.
DIAGNOSTICS_TOPIC = '/diagnostics'
TIMEOUT = 60.0  # s: long enough for discovery and start-up on a loaded 2-core machine


def domain_id_for(module: str) -> int:
    """Return a ROS_DOMAIN_ID in 1..101 of the test module's own (stable across runs)."""
    return 1 + zlib.crc32(module.encode()) % 101


def ros_env(domain_id: int) -> dict[str, str]:
    """Environment of a child process: loopback-only Fast DDS on ``domain_id``.

    The repository's ``config/fastdds_localhost.xml`` is the profile, and every inherited
    setting that would reach further is replaced (``loopback_environment`` of
    :mod:`monowheel_sim.ros_environment`, docs/security.md).
    """
    env = loopback_environment(os.environ, ROOT / 'config' / PROFILE_NAME)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['PYTHONUNBUFFERED'] = '1'
    # A child that hangs is sent SIGABRT (NodeProcess.stop): its threads' stacks go to stderr.
    env['PYTHONFAULTHANDLER'] = '1'
    env['RCUTILS_COLORIZED_OUTPUT'] = '0'
    env['PYTHONPATH'] = os.pathsep.join(filter(None, [str(ROOT), env.get('PYTHONPATH')]))
    return env


class NodeProcess:
    """``sim_node`` in a child process (``python -m monowheel_sim.nodes.sim_node``).

    ``module`` starts another node module the same way (e.g.
    ``monowheel_sim.nodes.controller_node``).
    """

    def __init__(self, domain_id: int, params_file: Path | None = None, *,
                 namespace: str = '', params: dict[str, Any] | None = None,
                 log_dir: Path, module: str = 'monowheel_sim.nodes.sim_node') -> None:
        """Start the node; ``params`` become ``-p name:=value`` overrides."""
        cmd = [sys.executable, '-m', module, '--ros-args']
        if params_file is not None:
            cmd += ['--params-file', str(params_file)]
        if namespace:
            cmd += ['-r', f'__ns:={namespace}']
        for name, value in (params or {}).items():
            text = ('true' if value else 'false') if isinstance(value, bool) else repr(value)
            cmd += ['-p', f'{name}:={text}']
        log_dir.mkdir(parents=True, exist_ok=True)
        tag = f'{namespace.strip("/") or "root"}-{time.monotonic_ns()}'
        if module != 'monowheel_sim.nodes.sim_node':
            tag = f'{module.rsplit(".", 1)[-1]}-{tag}'
        self.stdout_path = log_dir / f'{tag}.out'
        self.stderr_path = log_dir / f'{tag}.err'
        self._out = self.stdout_path.open('wb')
        self._err = self.stderr_path.open('wb')
        self.proc = subprocess.Popen(cmd, cwd=ROOT, env=ros_env(domain_id), stdout=self._out,
                                     stderr=self._err)

    def wait(self, timeout: float = TIMEOUT) -> int:
        """Wait for the process to end and return its exit status."""
        try:
            return self.proc.wait(timeout)
        finally:
            self._out.close()
            self._err.close()

    def stop(self, sig: int = signal.SIGINT, timeout: float = TIMEOUT) -> int:
        """Send ``sig`` and wait; kill it if it does not end in time. Returns the status."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.wait(timeout)
        except subprocess.TimeoutExpired:
            # Where is it stuck? faulthandler (PYTHONFAULTHANDLER) writes every thread's
            # stack on SIGABRT; the failure shows them.
            self.proc.send_signal(signal.SIGABRT)
            try:
                self.proc.wait(10.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(TIMEOUT)
            stacks = self.stderr.rsplit('Fatal Python error', 1)
            where = 'Fatal Python error' + stacks[1] if len(stacks) == 2 else '(no stacks)'
            msg = f'{self.proc.args!r} did not end within {timeout} s of signal {sig}:\n{where}'
            raise AssertionError(msg) from None

    @property
    def stderr(self) -> str:
        """Everything the node wrote to stderr so far."""
        return self.stderr_path.read_text(errors='replace')

    @property
    def stdout(self) -> str:
        """Everything the node wrote to stdout so far."""
        return self.stdout_path.read_text(errors='replace')


class Probe:
    """A test-side rclpy node spinning in a background thread, recording messages."""

    def __init__(self, domain_id: int, name: str = 'probe') -> None:
        """Create a context on ``domain_id``, the node and its executor thread."""
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._lock = threading.Lock()
        self._messages: dict[str, list[tuple[float, Any]]] = defaultdict(list)
        self._subs: dict[str, Any] = {}
        self._diagnostics: set[str] = set()  # namespaces of subscribe_diagnostics
        self._pubs: dict[str, Any] = {}
        self._clients: dict[str, Any] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        """Stop spinning and shut the context down."""
        self._stop.set()
        self._thread.join(TIMEOUT)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    # ------------------------------------------------------------------ topics

    def subscribe(self, topic: str, msg_type: type, *, best_effort: bool = False) -> None:
        """Record every message on ``topic`` with its wall-clock arrival time."""
        if topic in self._subs:
            return
        qos = QoSProfile(depth=1000)
        if best_effort:
            qos.reliability = ReliabilityPolicy.BEST_EFFORT

        def record(msg: Any, topic: str = topic) -> None:
            with self._lock:
                self._messages[topic].append((time.monotonic(), msg))

        self._subs[topic] = self.node.create_subscription(msg_type, topic, record, qos)

    def subscribe_diagnostics(self, namespace: str) -> str:
        """Record the ``/diagnostics`` messages of the nodes in ``namespace``; return their key.

        The package's nodes publish on the absolute ``/diagnostics``, each status named
        ``<node's fully qualified name>: <task>``. A message is recorded under the key
        ``f'{namespace}/diagnostics'`` (what :meth:`messages`, :meth:`wait_for` and
        :meth:`clear` take) when a status in it is of a node directly in ``namespace``.
        """
        key = f'{namespace.rstrip("/")}/diagnostics'
        self._diagnostics.add(namespace.rstrip('/') or '/')
        if DIAGNOSTICS_TOPIC in self._subs:
            return key

        def record(msg: Any) -> None:
            spaces = {status.name.split(': ', 1)[0].rsplit('/', 1)[0] or '/'
                      for status in msg.status}
            now = time.monotonic()
            with self._lock:
                for ns in spaces & self._diagnostics:
                    self._messages[f'{ns.rstrip("/")}/diagnostics'].append((now, msg))

        self._subs[DIAGNOSTICS_TOPIC] = self.node.create_subscription(
            DiagnosticArray, DIAGNOSTICS_TOPIC, record, QoSProfile(depth=1000))
        return key

    def messages(self, topic: str) -> list[Any]:
        """Return a copy of the messages received on ``topic`` so far."""
        with self._lock:
            return [m for _, m in self._messages[topic]]

    def clear(self, topic: str | None = None) -> None:
        """Forget the recorded messages (of one topic or all)."""
        with self._lock:
            if topic is None:
                self._messages.clear()
            else:
                self._messages[topic].clear()

    def publish(self, topic: str, msg: Any) -> None:
        """Publish ``msg`` on ``topic`` (reliable, depth 10)."""
        if topic not in self._pubs:
            self._pubs[topic] = self.node.create_publisher(type(msg), topic, 10)
        self._pubs[topic].publish(msg)

    def wait_for_subscriber(self, topic: str, timeout: float = TIMEOUT) -> None:
        """Wait until the node's publisher on ``topic`` has matched a subscriber."""
        wait_until(lambda: self._pubs[topic].get_subscription_count() > 0, timeout,
                   f'no subscriber on {topic}')

    def wait_for(self, topic: str, predicate: Callable[[Any], bool] = lambda _m: True,
                 timeout: float = TIMEOUT) -> Any:
        """Wait for (and return) the first recorded message on ``topic`` matching."""
        found: list[Any] = []

        def check() -> bool:
            for m in self.messages(topic):
                if predicate(m):
                    found.append(m)
                    return True
            return False

        wait_until(check, timeout, f'no matching message on {topic}')
        return found[0]

    # ------------------------------------------------------------------ services, params

    def call(self, srv_type: type, name: str, request: Any, timeout: float = TIMEOUT,
             retry: bool = False) -> Any:
        """Call a service and return its response.

        ``retry`` (for idempotent services only): send the request again every
        :data:`RETRY_S` without a response. wait_for_service is true once the server's request
        reader is discovered, which can be before the server has discovered the client's
        response reader: the first response is then lost (seen under load, with a parameter
        request answered in 2 s alone timing out after 60 s in the full suite).
        """
        client = self._clients.get(name)
        if client is None:
            client = self._clients[name] = self.node.create_client(srv_type, name)
        if not client.wait_for_service(timeout_sec=timeout):
            msg = f'service {name} not available'
            raise TimeoutError(msg)
        end = time.monotonic() + timeout
        future = client.call_async(request)
        while retry:
            try:
                wait_until(future.done, min(RETRY_S, max(end - time.monotonic(), 0.0)),
                           f'no response from {name}')
                break
            except TimeoutError:
                if time.monotonic() >= end:
                    raise
                future = client.call_async(request)
        wait_until(future.done, max(end - time.monotonic(), 0.0), f'no response from {name}')
        return future.result()

    def set_parameters(self, node: str, params: Iterable[Parameter]) -> list[Any]:
        """Set parameters of ``node`` (fully qualified); returns the SetParametersResults."""
        from rcl_interfaces.srv import SetParameters
        req = SetParameters.Request(parameters=[p.to_parameter_msg() for p in params])
        return list(self.call(SetParameters, f'{node}/set_parameters', req).results)

    def get_parameters(self, node: str, names: list[str]) -> list[Any]:
        """Get parameter values (rcl_interfaces/ParameterValue) of ``node``."""
        from rcl_interfaces.srv import GetParameters
        req = GetParameters.Request(names=names)
        return list(self.call(GetParameters, f'{node}/get_parameters', req, retry=True).values)


#: Seconds without a response after which an idempotent request is sent again.
RETRY_S = 3.0


def wait_until(condition: Callable[[], bool], timeout: float = TIMEOUT,
               what: str = 'condition') -> None:
    """Poll ``condition`` every 20 ms until true; TimeoutError naming ``what`` after timeout."""
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            msg = f'timed out after {timeout:g} s: {what}'
            raise TimeoutError(msg)
        time.sleep(0.02)


def stamp_ns(msg: Any) -> int:
    """Return the header stamp of ``msg`` (or a Clock's time) in nanoseconds."""
    t = msg.clock if hasattr(msg, 'clock') else msg.header.stamp
    return t.sec * 1_000_000_000 + t.nanosec


def diagnostics_values(msg: Any, name_suffix: str) -> dict[str, str]:
    """Key/values of the status whose name ends with ``name_suffix`` in a DiagnosticArray."""
    for status in msg.status:
        if status.name.endswith(name_suffix):
            return {kv.key: kv.value for kv in status.values}
    msg_text = f'no diagnostic status ending in {name_suffix!r}'
    raise KeyError(msg_text)


def diagnostics_status(msg: Any, name_suffix: str) -> Any:
    """Return the DiagnosticStatus whose name ends with ``name_suffix``."""
    for status in msg.status:
        if status.name.endswith(name_suffix):
            return status
    msg_text = f'no diagnostic status ending in {name_suffix!r}'
    raise KeyError(msg_text)


class RawRecorder:
    """Every message on a topic, kept serialized (cheap enough to keep up with a fast sim).

    A raw subscription on ``probe``'s node (depth 1000, reliable unless ``best_effort``):
    the callback only appends the bytes; :meth:`messages` deserialises them on demand. A
    Python subscriber that deserialises every sample falls behind a sim at real_time_factor 0
    and loses samples from a keep-last-10 writer; taking the bytes only costs far less.
    """

    def __init__(self, probe: Probe, topic: str, msg_type: type, *,
                 best_effort: bool = False) -> None:
        """Subscribe ``topic`` (``msg_type``) on ``probe``'s node."""
        self.msg_type = msg_type
        self._lock = threading.Lock()
        self._raw: list[bytes] = []
        qos = QoSProfile(depth=1000)
        if best_effort:
            qos.reliability = ReliabilityPolicy.BEST_EFFORT
        self.subscription = probe.node.create_subscription(msg_type, topic, self._record, qos,
                                                           raw=True)

    def _record(self, data: bytes) -> None:
        with self._lock:
            self._raw.append(data)

    def clear(self) -> None:
        """Forget the messages recorded so far."""
        with self._lock:
            self._raw.clear()

    def count(self) -> int:
        """Return the number of messages recorded so far."""
        with self._lock:
            return len(self._raw)

    def last(self) -> Any:
        """Return the newest message recorded, deserialised (None if there is none)."""
        from rclpy.serialization import deserialize_message
        with self._lock:
            data = self._raw[-1] if self._raw else None
        return None if data is None else deserialize_message(data, self.msg_type)

    def messages(self) -> list[Any]:
        """Return the messages recorded so far, deserialised."""
        from rclpy.serialization import deserialize_message
        with self._lock:
            raw = list(self._raw)
        return [deserialize_message(data, self.msg_type) for data in raw]
