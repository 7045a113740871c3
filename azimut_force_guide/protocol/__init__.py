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
The AZIMUT-3 CAN protocol: DBC codec, typed records, sample assembly, candump logs.

Free of ROS and of python-can: the bridge node brings the bus, this package the meaning. The
codec (cantools) loads on first use, so that the records and the assembly can be imported by
code that must stay numpy-only (the simulator).
"""

import importlib

from azimut_force_guide.protocol.assembly import COUNTER_MODULO, Sample, SampleAssembler, WheelSet
from azimut_force_guide.protocol.candump import format_frame, LogFrame, read_candump, write_candump
from azimut_force_guide.protocol.messages import (
    Estop,
    EstopReason,
    FaultCode,
    HandleWrench,
    IcrCommand,
    RobotState,
    RobotStatus,
    SteerState,
    WheelState,
)

__all__ = [
    'COUNTER_MODULO',
    'AzimutCodec',
    'DecodeError',
    'Estop',
    'EstopReason',
    'FaultCode',
    'HandleWrench',
    'IcrCommand',
    'LogFrame',
    'RobotState',
    'RobotStatus',
    'Sample',
    'SampleAssembler',
    'SteerState',
    'WheelSet',
    'WheelState',
    'default_dbc_path',
    'format_frame',
    'read_candump',
    'write_candump',
]


_LAZY = {'AzimutCodec', 'DecodeError', 'default_dbc_path'}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module('azimut_force_guide.protocol.codec'), name)
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
