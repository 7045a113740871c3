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

"""Helpers shared by the nodes."""

import gc
import time
import weakref

from azimut_force_guide.nodes.ros_common import freeze_heap, Periodic, publish_when_heard
from geometry_msgs.msg import PointStamped
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile

from ..can_tiers import PATIENCE_S


def spin_until(executor, predicate) -> bool:
    """Spin until predicate() holds, or PATIENCE_S (only a broken test waits that long)."""
    deadline = time.monotonic() + PATIENCE_S
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return bool(predicate())


def test_an_observer_message_is_made_and_sent_only_when_someone_listens():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('publish_when_heard', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        publisher = node.create_publisher(PointStamped, 'observed', QoSProfile(depth=10))
        made = []

        def make():
            made.append(1)
            return PointStamped()

        assert publish_when_heard(publisher, make) is False and not made
        received = []
        node.create_subscription(PointStamped, 'observed', received.append, 10)
        assert spin_until(executor, lambda: publisher.get_subscription_count() == 1)
        assert publish_when_heard(publisher, make) is True and made == [1]
        assert spin_until(executor, lambda: received)
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()


class _Cycle:
    """An object in a reference cycle: only the cyclic collector can free it."""

    def __init__(self) -> None:
        self.me = self


def test_the_frozen_heap_is_out_of_the_collectors_way_and_new_garbage_still_goes():
    before = _Cycle()
    try:
        freeze_heap()
        assert gc.get_freeze_count() > 0
        assert not any(o is before for o in gc.get_objects())  # no collection scans it
        after = weakref.ref(_Cycle())
        assert after() is not None
        gc.collect()
        assert after() is None  # a cycle made later is still collected
    finally:
        gc.unfreeze()


def test_periodic_is_due_at_the_first_tick_then_once_a_period_after_the_last_time_due():
    every = Periodic(1.0)
    ticks = [5.0, 5.4, 5.99, 6.0, 6.5, 7.2, 7.9, 8.2]
    assert [t for t in ticks if every.due(t)] == [5.0, 6.0, 7.2, 8.2]
