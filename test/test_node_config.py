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

"""The nodes' configs: what they derive from their parameters."""

from azimut_force_guide.node_config import BridgeNodeConfig
from azimut_force_guide.parameter_fields import build
import pytest


@pytest.mark.parametrize(
    ('bus_type', 'echoed'),
    # An adapter not known to echo (pcan): read back, our frame would be a second master
    # (a hold that shows), not another node's replay of ours swallowed as an echo.
    [
        ('socketcan', False),
        ('virtual', False),
        ('udp_multicast', True),
        ('gs_usb', True),  # candleLight firmware echoes every frame it sends
        ('pcan', False),
    ],
)
def test_the_bridge_knows_whether_its_bus_gives_our_frames_back(bus_type, echoed):
    config = build(BridgeNodeConfig, {'can_bus_type': bus_type})
    assert config.bridge.own_frames_echoed is echoed
