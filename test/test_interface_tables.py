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
"""The docs' topic tables and diagnostics keys, checked against the nodes that they describe.

Each node is built in this process, so that its publishers and subscriptions carry their whole
QoS (discovery does not carry history and depth). Every row of a table must be an endpoint of
the node with that type, direction and QoS, and every endpoint of the node must have a row
(rclpy's own ``/rosout`` and ``/parameter_events`` publishers aside). Every key of a
diagnostics status must be named in the docs' bullet of that status, and every key-like name
in the bullet must be a key or a parameter.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
import re
from typing import Any

import pytest
import rclpy
from rclpy.context import Context
from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from ros_helpers import ROOT, domain_id_for

from monowheel_sim.config import SIM_NODE_OPTION_NAMES
from monowheel_sim.config.controller import CONTROLLER_OPTION_NAMES
from monowheel_sim.model import PARAMETER_NAMES

DOMAIN = domain_id_for(__name__)
RCLPY_OWN = {'/rosout', '/parameter_events'}  # publishers every rclpy node has


@pytest.fixture
def context() -> Iterator[Context]:
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN, signal_handler_options=SignalHandlerOptions.NO)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def table_rows(doc: Path, heading: str) -> list[list[str]]:
    """Return the rows (cells, stripped) of the first markdown table after ``heading``."""
    lines = doc.read_text(encoding='utf-8').splitlines()
    start = lines.index(heading)
    rows: list[list[str]] = []
    for line in lines[start + 1:]:
        if line.startswith('|'):
            rows.append([c.strip() for c in line.strip().strip('|').split('|')])
        elif rows:
            break
    return rows[2:]  # without the header and the --- row


def documented_qos(text: str) -> dict[str, Any]:
    """Return the QoS facts a table cell names: reliability, depth, durability."""
    facts: dict[str, Any] = {}
    if 'best effort' in text:
        facts['reliability'] = ReliabilityPolicy.BEST_EFFORT
    elif 'reliable' in text:
        facts['reliability'] = ReliabilityPolicy.RELIABLE
    depth = re.search(r'keep last (\d+)', text)
    if depth:
        facts['history'] = HistoryPolicy.KEEP_LAST
        facts['depth'] = int(depth.group(1))
    if 'transient local' in text or 'transient_local' in text:
        facts['durability'] = DurabilityPolicy.TRANSIENT_LOCAL
    elif 'volatile' in text:
        facts['durability'] = DurabilityPolicy.VOLATILE
    return facts


def type_name(cls: type) -> str:
    """``pkg/Name`` of a message class."""
    return f'{cls.__module__.split(".")[0]}/{cls.__name__}'


def endpoints(node: Any) -> list[tuple[str, str, str, Any]]:
    """(topic, direction, type, qos) of every publisher and subscription of ``node``."""
    ns = node.get_namespace().rstrip('/')
    found = []
    for direction, items in (('out', node.publishers), ('in', node.subscriptions)):
        for item in items:
            name = item.topic_name
            if direction == 'out' and name in RCLPY_OWN:
                continue
            relative = name[len(ns) + 1:] if ns and name.startswith(ns + '/') else (
                name.lstrip('/') if not ns and name.count('/') == 1 else name)
            found.append((relative, direction, type_name(item.msg_type), item.qos_profile))
    return found


def check_table(rows: list[list[str]], node: Any) -> None:
    """Every row is an endpoint (type, direction, QoS) and every endpoint has its rows."""
    actual = endpoints(node)
    matched: set[int] = set()
    for row in rows:
        topic_cell, type_cell, direction, qos_cell = row[:4]
        topic = re.match(r'`([^`]+)`', topic_cell)
        assert topic, row
        name = topic.group(1)
        typ = re.match(r'([a-z_]+)/([A-Za-z0-9]+)', type_cell)
        assert typ, row
        wanted = documented_qos(qos_cell)
        hits = [i for i, (t, d, ty, _) in enumerate(actual)
                if t == name.lstrip('/') or t == name]
        hits = [i for i in hits if actual[i][1] == direction and i not in matched]
        assert hits, f'{row}: no {direction} endpoint {name} on {node.get_name()}'
        # Two readers of one topic (controller_node's joint_states): the row's QoS picks one.
        i = next((i for i in hits if all(getattr(actual[i][3], k) == v
                                         for k, v in wanted.items())), hits[0])
        matched.add(i)
        _, _, ty, qos = actual[i]
        assert ty == f'{typ.group(1)}/{typ.group(2)}', (row, ty)
        for key, value in wanted.items():
            assert getattr(qos, key) == value, (row, key, getattr(qos, key))
    missing = [a[:3] for i, a in enumerate(actual) if i not in matched]
    assert not missing, f'endpoints of {node.get_name()} without a row in the docs: {missing}'


def test_sim_node_topic_table(context: Context) -> None:
    from monowheel_sim.nodes.sim_node import SimNode

    node = SimNode('sim_node', context=context)
    try:
        rows = table_rows(ROOT / 'docs' / 'ros_interfaces.md', '## Topics')
        # /tf needs tf2_msgs (not on PyPI): its row stands only where the node has it.
        names = {e[0] for e in endpoints(node)}
        rows = [r for r in rows if not r[0].startswith('`/tf') or 'tf' in names]
        check_table(rows, node)
    finally:
        node.destroy_node()


def test_controller_node_topic_table(context: Context) -> None:
    from monowheel_sim.nodes.controller_node import ControllerNode

    node = ControllerNode('controller_node', context=context)
    try:
        check_table(table_rows(ROOT / 'docs' / 'control.md', '## controller_node interfaces'),
                    node)
    finally:
        node.destroy_node()


def bullet(doc: Path, marker: str) -> str:
    """Return the docs' bullet that starts with ``marker``, its continuation included."""
    lines = doc.read_text(encoding='utf-8').splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith(f'- {marker}'))
    text = [lines[start]]
    for line in lines[start + 1:]:
        if not line.startswith('  '):
            break
        text.append(line)
    return ' '.join(text)


def check_keys(text: str, keys: set[str], parameters: set[str], what: str) -> None:
    named = set(re.findall(r'`([a-z][a-z0-9_]*)`', text))
    assert not keys - named, f'{what}: keys the docs do not name: {sorted(keys - named)}'
    key_like = {n for n in named if '_' in n}
    stray = key_like - keys - parameters
    assert not stray, f'{what}: names in the docs that are neither keys nor parameters: {stray}'


def test_sim_node_diagnostics_keys_are_the_documented_ones(context: Context) -> None:
    from monowheel_sim.nodes.sim_node import SimNode

    node = SimNode('sim_node', context=context)
    sent: list[Any] = []
    try:
        node._pub_diag.publish = sent.append  # type: ignore[method-assign]
        node._inbox.call(node._publish_diagnostics)
    finally:
        node.destroy_node()
    (msg,) = sent
    doc = ROOT / 'docs' / 'ros_interfaces.md'
    parameters = set(SIM_NODE_OPTION_NAMES) | set(PARAMETER_NAMES)
    for status in msg.status:
        task = status.name.rsplit(': ', 1)[1]
        check_keys(bullet(doc, f'`sim_node: {task}`'), {kv.key for kv in status.values},
                   parameters, f'sim_node: {task}')
    assert {s.name.rsplit(': ', 1)[1] for s in msg.status} == {'timing', 'commands', 'vehicle'}


def test_controller_node_diagnostics_keys_are_the_documented_ones(context: Context) -> None:
    from monowheel_sim.nodes.controller_node import ControllerNode

    node = ControllerNode('controller_node', context=context)
    sent: list[Any] = []
    try:
        node._pub_diag.publish = sent.append  # type: ignore[method-assign]
        node._publish_diagnostics()
    finally:
        node.destroy_node()
    (msg,) = sent
    (status,) = msg.status
    lines = (ROOT / 'docs' / 'control.md').read_text(encoding='utf-8').splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith('**Diagnostics**'))
    end = next(i for i in range(start + 1, len(lines)) if not lines[i].strip())
    check_keys(' '.join(lines[start:end]), {kv.key for kv in status.values},
               set(CONTROLLER_OPTION_NAMES) | set(PARAMETER_NAMES), 'controller_node: control')
