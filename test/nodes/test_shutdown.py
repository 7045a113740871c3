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

"""
SIGTERM and SIGINT with traffic flowing: the final stop, exit 0, no traceback, no FATAL line.

Bringup runs as its own process on python-can's udp_multicast bus (it crosses processes on a
machine without CAN); the robot side is push_forward.log in 8x slow motion, so that the process
keeps up on a loaded machine. The signal comes while the process is reading samples and
answering them.
"""

import signal
import sys
import uuid

from azimut_force_guide.protocol.codec import AzimutCodec
import can
import pytest

from ..can_tiers import Monitor, Player, wait_until
from ..processes import Watched
from ..support import another_private_domain, log_messages

CODEC = AzimutCodec()
SCALE = 8.0


@pytest.mark.parametrize('signal_number', [signal.SIGTERM, signal.SIGINT])
def test_a_signal_mid_traffic_ends_with_the_final_stop_and_no_traceback(signal_number):
    group = f'239.75.{uuid.uuid4().int % 250 + 1}.{uuid.uuid4().int % 250 + 1}'
    monitor = Monitor(can.Bus(interface='udp_multicast', channel=group))
    monitor.start()
    player_bus = can.Bus(interface='udp_multicast', channel=group)
    log = log_messages('push_forward.log', SCALE)
    player = Player(player_bus, [m for m in log if m.arbitration_id != 0x100])
    command = [
        sys.executable,
        '-m',
        'azimut_force_guide',
        'bringup',
        '--ros-args',
        '-p',
        'can_bus_type:=udp_multicast',
        '-p',
        f'can_interface:={group}',
        '-p',
        'auto_enable:=true',
        '-p',
        f'rate_hz:={100.0 / SCALE}',
        '-p',
        f'command_rate_hz:={100.0 / SCALE}',
        '-p',
        f'command_timeout_s:={0.05 * SCALE}',
        '-p',
        f'input_timeout_s:={0.1 * SCALE}',
        '-p',
        f'robot_status_timeout_s:={0.35 * SCALE}',  # the log's ROBOT_STATUS slowed down too
        '-p',
        'steer_rate_tolerance_rad_s:=10.0',  # its steer rates SCALE times its angles' now
    ]
    bringup = Watched(command, env={'ROS_DOMAIN_ID': another_private_domain(44)})
    try:
        wait_until(
            lambda: bringup.said('active: forwarding commands') or not bringup.running(),
            'bringup to start',
        )
        assert bringup.running(), bringup.text
        player.start()
        # Traffic flows: the process answers samples of the log.
        wait_until(
            lambda: len([m for m in monitor.frames if m.arbitration_id == 0x100]) > 20,
            'answers to the samples',
        )
        assert player.is_alive(), 'the signal must come while the log still plays'
        status = bringup.stop(signal_number)
    finally:
        if player.is_alive():
            player.stop()
        bringup.kill()
        monitor.stop()
        player_bus.shutdown()
        monitor._bus.shutdown()
    text = bringup.text
    assert status == 0, text
    assert 'Traceback' not in text and 'FATAL' not in text, text
    commands = monitor.commands(CODEC)
    last = commands[-1][1]
    assert (last.enable, last.velocity_ratio) == (False, 0.0), text
