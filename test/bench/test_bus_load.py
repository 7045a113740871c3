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
"""The bus-load benchmark's traffic: a full bus of a robot's frames, which nothing holds."""

from azimut_force_guide.bridge.bridge import Bridge, BridgeConfig, FaultUpdate, JointSample
from azimut_force_guide.protocol import AzimutCodec
from bench import bus_load, common
import pytest


def _played(samples, rate_hz, count):
    """Each played sample's frames, stamped on time (the example trial's, see sample_frames)."""
    for n, frames in enumerate(common.looped_messages(samples, rate_hz, count)[:count]):
        for message in frames:
            message.timestamp = n / rate_hz
            yield message


def _bridge_run(samples, rate_hz, count):
    """Give the samples an offline bridge at rate_hz made of the traffic, and its holds."""
    config = BridgeConfig(rate_hz=rate_hz, command_timeout_s=bus_load.COMMAND_TIMEOUT_S)
    bridge = Bridge(AzimutCodec(), config)
    joint_samples, holds = 0, set()
    for message in _played(samples, rate_hz, count):
        for event in bridge.on_frame(message):
            joint_samples += isinstance(event, JointSample)
            if isinstance(event, FaultUpdate) and event.reason:
                holds.add(event.reason)
    return joint_samples, holds


def test_the_traffic_fills_the_bus_with_the_frames_asked_for():
    samples, rate_hz, count = bus_load.robot_traffic(8000.0, 60.0)
    frames_per_sample = sum(len(s) for s in samples) / len(samples)
    assert abs(frames_per_sample * rate_hz - 8000.0) < 8.0
    assert count == int(rate_hz * 60.0)
    assert 880.0 < rate_hz < 900.0


# 8,000 frames/s: the bus full (888 Hz); 400: the guest's foreign-id run (43 Hz, where one lap
# of the trial in 256 samples was its motion 1.3 times too fast, held every lap).
@pytest.mark.parametrize('frames_per_s', [8000.0, 400.0])
def test_the_bridge_holds_nothing_on_the_traffic_across_a_lap(frames_per_s):
    samples, rate_hz, _ = bus_load.robot_traffic(frames_per_s, 60.0)
    count = len(samples) + 300  # the lap's wrap included
    joint_samples, holds = _bridge_run(samples, rate_hz, count)
    assert joint_samples == count
    assert holds == set()


def test_the_trial_played_at_that_rate_as_recorded_is_held():
    # Why robot_traffic resamples: the 100 Hz trial played 8.9 times faster is wheels turning
    # faster than their speeds say, held for the whole run.
    _, rate_hz, _ = bus_load.robot_traffic(8000.0, 60.0)
    trial = common.sample_frames()
    _, holds = _bridge_run(trial, rate_hz, 400)
    assert any('wheel speed disagrees with the encoder' in reason for reason in holds)
