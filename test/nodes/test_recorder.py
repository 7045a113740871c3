# Copyright 2026 The azimut_force_guide authors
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

"""The recorder writes a rosbag2 (MCAP) that rosbags (and so `ros2 bag`) reads back exactly."""

from __future__ import annotations

import threading

from azimut_force_guide.errors import AzimutError
from azimut_force_guide.nodes.messages import time_msg
from azimut_force_guide.nodes.recorder import BagRecorderNode, TRIAL_TOPICS
from azimut_force_guide.nodes.ros_common import LATCHED_QOS
from geometry_msgs.msg import WrenchStamped
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores
from std_msgs.msg import Bool
import yaml

from ..can_tiers import wait_until
from ..support import stop_spinning


def test_every_message_is_recorded_and_reads_back(ros, tmp_path):
    bag = tmp_path / 'bag'
    recorder = BagRecorderNode(bag)
    probe = rclpy.create_node('recorder_probe')
    wrench = probe.create_publisher(WrenchStamped, 'handle_wrench', 10)
    estop = probe.create_publisher(Bool, 'estop', LATCHED_QOS)
    estop.publish(Bool(data=True))  # before discovery: latched, so still recorded
    executor = SingleThreadedExecutor()
    executor.add_node(recorder)
    executor.add_node(probe)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        wait_until(
            lambda: (
                recorder.count_publishers('/handle_wrench') == 1
                and wrench.get_subscription_count() == 1
            ),
            'the recorder and the publisher discovering each other',
        )
        for i in range(50):
            message = WrenchStamped()
            message.header.stamp = time_msg(1_000_000_000 + i)
            message.wrench.force.x = float(i)
            wrench.publish(message)
        wait_until(lambda: recorder.counts['/handle_wrench'] == 50, 'the 50 wrenches recorded')
        wait_until(lambda: recorder.counts['/estop'] == 1, 'the latched e-stop recorded')
    finally:
        stop_spinning(executor, spinner)
        recorder.close()
        recorder.close()  # idempotent
        recorder.destroy_node()
        probe.destroy_node()
    metadata = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert metadata['storage_identifier'] == 'mcap' and metadata['version'] == 8
    assert metadata['message_count'] == 51
    # Latched topics offer transient-local durability (1), so `ros2 bag play` latches them too.
    qos = {
        t['topic_metadata']['name']: yaml.safe_load(t['topic_metadata']['offered_qos_profiles'])
        for t in metadata['topics_with_message_count']
    }
    assert qos['/estop'][0]['durability'] == 1 and qos['/handle_wrench'][0]['durability'] == 2
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        assert {c.topic for c in reader.connections} == {t.name for t in TRIAL_TOPICS}
        forces = [
            reader.deserialize(raw, c.msgtype).wrench.force.x
            for c, _, raw in reader.messages()
            if c.topic == '/handle_wrench'
        ]
        estops = [
            reader.deserialize(raw, c.msgtype).data
            for c, _, raw in reader.messages()
            if c.topic == '/estop'
        ]
    assert forces == [float(i) for i in range(50)]
    assert estops == [True]


def test_an_existing_bag_is_never_overwritten(ros, tmp_path):
    (tmp_path / 'bag').mkdir()
    with pytest.raises(AzimutError, match='already exists'):
        BagRecorderNode(tmp_path / 'bag')


@pytest.mark.parametrize('where', ['a dangling symlink', 'under a file'])
def test_a_bag_that_cannot_be_created_is_a_clear_error(ros, tmp_path, where):
    # Neither passes the "already exists" check: the writer's open is what refuses them.
    if where == 'a dangling symlink':
        bag = tmp_path / 'bag'
        bag.symlink_to(tmp_path / 'nowhere')
    else:
        (tmp_path / 'file').write_text('')
        bag = tmp_path / 'file' / 'bag'
    with pytest.raises(AzimutError, match=f'{bag}: cannot create the bag: '):
        BagRecorderNode(bag)
    assert not (tmp_path / 'nowhere').exists()


class Spinning:
    """A recorder and a probe node spinning on one executor (a context manager)."""

    def __init__(self, bag) -> None:
        self.recorder = BagRecorderNode(bag)
        self.probe = rclpy.create_node('recorder_probe')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.recorder)
        self.executor.add_node(self.probe)
        self.spinner = threading.Thread(target=self.executor.spin, daemon=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        stop_spinning(self.executor, self.spinner)
        try:
            self.recorder.close()
        except AzimutError:
            pass  # the test that made it fail checked it
        self.recorder.destroy_node()
        self.probe.destroy_node()


def test_latched_changes_that_come_together_are_all_recorded(ros, tmp_path):
    # An e-stop latched, released and latched again before the executor took the first: a
    # depth-1 reader had kept the last one alone (the review's probe: 2 of 3 recorded).
    with Spinning(tmp_path / 'bag') as rig:
        estop = rig.probe.create_publisher(Bool, 'estop', LATCHED_QOS)
        wait_until(lambda: estop.get_subscription_count() == 1, 'the recorder discovering it')
        for value in (True, False, True):
            estop.publish(Bool(data=value))  # nobody spins yet: all three wait in the reader
        rig.spinner.start()
        wait_until(lambda: rig.recorder.counts['/estop'] == 3, 'the three e-stop changes')


def test_a_failing_disk_stops_the_recording_not_the_executor(ros, tmp_path):
    bag = tmp_path / 'bag'
    with Spinning(bag) as rig:
        recorder = rig.recorder
        ticks = []
        rig.probe.create_timer(0.01, lambda: ticks.append(1))
        wrench = rig.probe.create_publisher(WrenchStamped, 'handle_wrench', 10)

        def full(*args):
            raise OSError(28, 'No space left on device')

        recorder._writer.write = full  # rosbags writes a chunk out inside write()
        rig.spinner.start()
        wait_until(lambda: wrench.get_subscription_count() == 1, 'the recorder discovering it')
        wrench.publish(WrenchStamped())
        wait_until(lambda: recorder.error, 'the recording to stop')
        assert 'No space left on device' in recorder.error
        # The executor (in the demo: the robot's nodes') spins on, and nothing more is written.
        mark = len(ticks)
        wait_until(lambda: len(ticks) > mark + 5, 'the probe timer after the failure')
        assert rig.spinner.is_alive() and recorder.counts['/handle_wrench'] == 0
        stop_spinning(rig.executor, rig.spinner)
        with pytest.raises(AzimutError, match='recording stopped: .*No space left'):
            recorder.close()
