"""The AZIMUT-3 CAN protocol: DBC codec, typed records, sample assembly, candump logs.

Free of ROS and of python-can: the bridge node brings the bus, this package the meaning. The
codec (cantools) loads on first use, so that the records and the assembly can be imported by
code that must stay numpy-only (the simulator).
"""

import importlib

from azimut_force_guide.protocol.assembly import COUNTER_MODULO, Sample, SampleAssembler, WheelSet
from azimut_force_guide.protocol.candump import LogFrame, format_frame, read_candump, write_candump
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
