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

from azimut_force_guide.bridge.error_frames import BusState, decode_error_frame
import pytest


@pytest.mark.parametrize(
    ('error_class', 'flags', 'state', 'cause'),
    [
        (0x004, 0x04, BusState.WARNING, 'rx_warning'),
        (0x004, 0x08, BusState.WARNING, 'tx_warning'),
        (0x004, 0x10, BusState.PASSIVE, 'rx_passive'),
        (0x004, 0x20, BusState.PASSIVE, 'tx_passive'),
        (0x004, 0x40, BusState.ACTIVE, 'back_to_active'),
        (0x040, 0x00, BusState.BUS_OFF, 'bus_off'),
        (0x100, 0x00, BusState.ACTIVE, 'restarted'),
        (0x008, 0x00, None, 'protocol_violation'),
        (0x020, 0x00, None, 'no_ack'),
    ],
)
def test_decode(error_class, flags, state, cause):
    info = decode_error_frame(error_class, bytes([0, flags, 0, 0, 0, 0, 0, 0]))
    assert info.state is state
    assert cause in info.causes


def test_short_payload_is_tolerated():
    assert decode_error_frame(0x004, b'').causes == ('controller',)
