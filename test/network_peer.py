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
"""The other host of test_network.py: what a peer that lists this host can do to sim_node.

    python test/network_peer.py --anchor /exposed --torque 1.25 /exposed /safe

Run in a network namespace of its own, with ``ROS_STATIC_PEERS`` naming the test's namespace.
For every namespace ``NS`` given it publishes ``NS/cmd_torque`` (every 50 ms), calls
``NS/sim_node/reset`` and reads ``/diagnostics`` (the statuses of ``NS/sim_node``), and records
whether it discovered ``NS/sim_node``, whether the command publisher matched a subscription,
whether the reset answered and whether the node's diagnostics showed the command applied. It
prints its findings as a JSON line whenever they change: ``{NS: {"node": bool, "matched":
int, "reset": bool, "applied": bool}, ..., "anchor_after_s": float or null, "window_done":
bool}``.
``anchor_after_s`` is when the anchor namespace's node had done all four; ``window_done`` turns
true once twice that time plus 4 s
have passed (every other namespace then had twice the time the anchor needed and more than
one participant announcement period of Fast DDS, 3 s). It runs until its stdin is closed.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.node import Node
from rclpy.task import Future
from std_msgs.msg import Float64
from std_srvs.srv import Trigger


def main() -> int:
    """Probe the namespaces until stdin closes, printing the findings; 0."""
    parser = argparse.ArgumentParser()
    parser.add_argument('namespaces', nargs='+')
    parser.add_argument('--anchor', required=True)
    parser.add_argument('--torque', type=float, required=True)
    args = parser.parse_args()
    closed = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), closed.set()), daemon=True).start()
    rclpy.init()
    node = Node('network_peer')
    pubs = {ns: node.create_publisher(Float64, f'{ns}/cmd_torque', 10) for ns in args.namespaces}
    clients = {ns: node.create_client(Trigger, f'{ns}/sim_node/reset')
               for ns in args.namespaces}
    found: dict[str, object] = {ns: {'node': False, 'matched': 0, 'reset': False,
                                     'applied': False} for ns in args.namespaces}

    def on_diagnostics(msg: DiagnosticArray) -> None:
        # /diagnostics is absolute: the status of NS's sim_node is named NS/sim_node: commands.
        for status in msg.status:
            ns = status.name.removesuffix('/sim_node: commands')
            if ns != status.name and ns in found:
                values = {kv.key: kv.value for kv in status.values}
                if float(values.get('cmd_torque', 'nan')) == args.torque:
                    entry = found[ns]
                    assert isinstance(entry, dict)
                    entry['applied'] = True

    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 10)
    found.update(anchor_after_s=None, window_done=False)
    futures: dict[str, Future] = {}
    start = time.monotonic()
    printed = ''
    while not closed.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
        seen = {f'{ns.rstrip("/")}/{name}' for name, ns in node.get_node_names_and_namespaces()}
        for ns in args.namespaces:
            pubs[ns].publish(Float64(data=args.torque))
            entry = found[ns]
            assert isinstance(entry, dict)
            entry['node'] = entry['node'] or f'{ns}/sim_node' in seen
            entry['matched'] = max(entry['matched'], pubs[ns].get_subscription_count())
            if ns not in futures and clients[ns].service_is_ready():
                futures[ns] = clients[ns].call_async(Trigger.Request())
            future = futures.get(ns)
            if future is not None and future.done() and future.result() is not None:
                entry['reset'] = bool(future.result().success)
        anchor = found[args.anchor]
        assert isinstance(anchor, dict)
        elapsed = time.monotonic() - start
        if found['anchor_after_s'] is None and all(anchor.values()):
            found['anchor_after_s'] = elapsed
        anchored_at = found['anchor_after_s']
        if isinstance(anchored_at, float) and elapsed > 2 * anchored_at + 4.0:
            found['window_done'] = True
        text = json.dumps(found)
        if text != printed:
            print(text, flush=True)
            printed = text
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
