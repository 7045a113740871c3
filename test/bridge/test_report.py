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

"""The bridge's diagnostics as data: levels and messages for each state of bus and robot."""

from dataclasses import replace

from azimut_force_guide.bridge.bridge import Bridge, BridgeConfig
from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.bridge.report import bridge_statuses, LinkInfo
from azimut_force_guide.diagnostics import ERROR, OK, STALE, WARN
from azimut_force_guide.protocol.codec import AzimutCodec
from azimut_force_guide.protocol.messages import RobotStatus, SteerState
import can
import pytest

CODEC = AzimutCodec()
LINK = LinkInfo('can0', 'socketcan', True, True, '', 1, 4_194_304, 4_194_304, 800.0, 100.0)


def status_frame(state, fault_code=0):
    data = CODEC.encode(RobotStatus(1, state, fault_code, 25.2, 0))[1]
    return can.Message(arbitration_id=0x140, data=data, is_extended_id=False, timestamp=1.0)


@pytest.fixture
def bridge():
    bridge = Bridge(CODEC, BridgeConfig())
    bridge.on_frame(status_frame(1))
    return bridge


def statuses(bridge, link=LINK, forwarding=True):
    bus, robot, commands = bridge_statuses('can_bridge', bridge, link, forwarding)
    return bus, robot, commands


def test_a_healthy_running_bridge_without_commands(bridge):
    bus, robot, commands = statuses(bridge)
    assert (bus.level, bus.message, bus.hardware_id) == (OK, 'bus active', 'can0')
    assert robot.level == OK and robot.message == 'running, fault none'
    assert ('battery_voltage_v', '25.20') in robot.values
    assert (commands.level, commands.message) == (WARN, 'no commands: stop commands')


def test_a_steering_module_at_its_limit_warns_and_a_disabled_one_is_listed(bridge):
    steer = [SteerState(i, 0.0, 0.0, 0.0, i != 0, False, i == 2, 7) for i in range(4)]
    for i, record in enumerate(steer):
        frame_id, data = CODEC.encode(record)
        stamp_s = 1.0 + 1e-4 * i
        frame = can.Message(arbitration_id=frame_id, data=data, is_extended_id=False)
        frame.timestamp = stamp_s
        bridge.on_frame(frame)
    _, robot, _ = statuses(bridge)
    assert robot.level == WARN
    assert robot.message == 'running, fault none; steering at its limit on wheel 2'
    assert ('steering_disabled_wheels', '0') in robot.values
    assert ('steering_at_limit_wheels', '2') in robot.values


def test_the_samples_lost_in_the_window_are_a_value_not_words(bridge):
    # The reason keeps its words while the count changes; the count is in the values.
    for counter in (0, 7):
        steer = [SteerState(w, 0.0, 0.0, 0.0, True, False, False, counter) for w in range(4)]
        for record in steer:
            frame_id, data = CODEC.encode(record)
            message = can.Message(
                arbitration_id=frame_id, data=data, is_extended_id=False, timestamp=1.0
            )
            bridge.on_frame(message)
    bus, robot, _ = statuses(bridge)
    assert ('samples_lost_in_window', '6') in bus.values
    assert 'samples lost on the bus: more than 5% of the last 100' in robot.message


def test_an_unconfigured_node_is_stale(bridge):
    bus, _, _ = statuses(bridge, replace(LINK, configured=False))
    assert bus.level == STALE and 'not configured' in bus.message


def test_a_dead_reader_is_a_down_bus(bridge):
    bus, _, _ = statuses(bridge, replace(LINK, reader_failure='Network is down'))
    assert bus.level == ERROR and bus.message == 'bus down (Network is down)'


def test_a_small_receive_buffer_warns(bridge):
    bus, _, _ = statuses(bridge, replace(LINK, receive_buffer_bytes=212_992))
    assert bus.level == WARN and 'below the 4194304 asked for' in bus.message


def test_bus_off_is_an_error_and_holds_the_robot(bridge):
    bridge.on_link_state(BusState.BUS_OFF, 1.0)
    bus, robot, commands = statuses(bridge)
    assert bus.level == ERROR and robot.level == ERROR and commands.level == ERROR
    assert commands.message == 'held (CAN bus bus-off): stop commands'


def test_a_faulted_robot_is_an_error_naming_the_fault(bridge):
    bridge.on_frame(status_frame(2, fault_code=3))
    _, robot, _ = statuses(bridge)
    assert robot.level == ERROR
    assert robot.message.startswith('fault, fault drive fault; robot reports fault')


def test_no_robot_status_yet_is_stale():
    _, robot, _ = statuses(Bridge(CODEC, BridgeConfig()))
    assert robot.level == STALE and robot.message == 'no ROBOT_STATUS yet'


def test_an_inactive_bridge_says_it_forwards_nothing(bridge):
    _, _, commands = statuses(bridge, forwarding=False)
    assert commands.message == 'inactive: stop commands, nothing forwarded'


def test_the_latched_estop_is_named(bridge):
    bridge.trigger_estop(1.0)
    _, robot, commands = statuses(bridge)
    assert robot.level == ERROR and ('estop_latched', 'True') in robot.values
    assert commands.message == 'e-stop latched: stop commands'
