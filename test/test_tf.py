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
"""/tf from sim_node: odom -> base_link, stamped like odom, switched by ``publish_tf``.

Where tf2_msgs is importable (a ROS install) the node broadcasts it; on the PyPI install path
(no tf2_msgs wheel) it says once at start-up that /tf is off. Both branches are tested, each
where it applies.
"""

from __future__ import annotations

from pathlib import Path

from nav_msgs.msg import Odometry
import pytest
from ros_helpers import NodeProcess, Probe, domain_id_for, stamp_ns, wait_until

from monowheel_sim.config import VehicleOptions
from monowheel_sim.model import MonowheelModel, MonowheelParams
from monowheel_sim.nodes import messages
from monowheel_sim.nodes.messages import Frames, Sample, StateMessages

DOMAIN = domain_id_for(__name__)
MODEL = MonowheelModel(MonowheelParams())
TF_OFF = '/tf is off: tf2_msgs is not installed'


def sample(theta2: float = 2.0, stamp: int = 1_234_000_000) -> Sample:
    state = MODEL.check_state((0.1, theta2, 0.0, 3.0, 0.25, 0.5, 0.0, 0.0))  # sliding
    return Sample(stamp, state, (1.0, 0.0), MODEL.evaluate(state, 1.0, 0.0))


def test_publish_tf_defaults_to_true_and_is_an_option():
    assert VehicleOptions.from_mapping({}).publish_tf is True
    assert VehicleOptions.from_mapping({'publish_tf': False}).publish_tf is False


def test_transform_is_the_odometry_pose_with_its_stamp():
    msgs = StateMessages(MODEL, Frames(odom='world', base='mw'))
    s = sample()
    odom = msgs.odometry(s)
    t = msgs.transform(s)
    assert (t.header.frame_id, t.child_frame_id) == ('world', 'mw')
    assert (t.header.stamp.sec, t.header.stamp.nanosec) == (odom.header.stamp.sec,
                                                            odom.header.stamp.nanosec)
    p = odom.pose.pose.position
    tr = t.transform.translation
    assert (tr.x, tr.y, tr.z) == (p.x, p.y, p.z)
    assert tr.x == MODEL.params.wheel_radius * 2.0 + 0.25  # the wheel centre: R*theta2 + slip
    assert tr.z == MODEL.params.wheel_radius
    q = t.transform.rotation
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)


@pytest.mark.skipif(not messages.TF_AVAILABLE, reason='tf2_msgs is not installed')
def test_tf_message_holds_the_transform():
    msgs = StateMessages(MODEL, Frames())
    tf = msgs.tf(sample())
    assert len(tf.transforms) == 1
    assert tf.transforms[0].child_frame_id == 'base_link'


@pytest.mark.skipif(messages.TF_AVAILABLE, reason='tf2_msgs is installed')
def test_without_tf2_msgs_tf_cannot_be_built():
    with pytest.raises(RuntimeError, match='tf2_msgs is not installed'):
        StateMessages(MODEL, Frames()).tf(sample())


def wait_for_log(node: NodeProcess, text: str) -> None:
    wait_until(lambda: 'simulating the' in node.stderr + node.stdout, what='node start-up')
    assert (text in node.stderr + node.stdout) is True


@pytest.mark.skipif(messages.TF_AVAILABLE, reason='tf2_msgs is installed: /tf is on')
def test_node_says_once_that_tf_is_off(tmp_path: Path):
    node = NodeProcess(DOMAIN, log_dir=tmp_path)
    try:
        wait_for_log(node, TF_OFF)
    finally:
        assert node.stop() == 0
    assert (node.stderr + node.stdout).count(TF_OFF) == 1


@pytest.mark.skipif(messages.TF_AVAILABLE, reason='tf2_msgs is installed: /tf is on')
def test_node_is_silent_about_tf_when_publish_tf_is_false(tmp_path: Path):
    node = NodeProcess(DOMAIN, params={'publish_tf': False}, log_dir=tmp_path)
    try:
        wait_until(lambda: 'simulating the' in node.stderr + node.stdout, what='start-up')
    finally:
        assert node.stop() == 0
    assert TF_OFF not in node.stderr + node.stdout


@pytest.mark.skipif(not messages.TF_AVAILABLE, reason='tf2_msgs is not installed: /tf is off')
def test_node_broadcasts_odom_to_base_link_stamped_like_odom(tmp_path: Path):
    probe = Probe(DOMAIN, 'tf_probe')
    node = NodeProcess(DOMAIN, log_dir=tmp_path)
    try:
        probe.subscribe('/tf', messages.TFMessage)
        probe.subscribe('/odom', Odometry)
        tf = probe.wait_for('/tf')
        t = tf.transforms[0]
        assert (t.header.frame_id, t.child_frame_id) == ('odom', 'base_link')
        odom_stamps = set()
        wait_until(lambda: bool(odom_stamps.update(
            stamp_ns(m) for m in probe.messages('/odom')) or stamp_ns(t) in odom_stamps),
            what='an odom message with the stamp of a /tf message')
    finally:
        probe.close()
        assert node.stop() == 0
