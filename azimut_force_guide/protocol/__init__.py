"""The AZIMUT-3 CAN protocol: DBC codec, typed records, sample assembly, candump logs.

Free of ROS and of python-can: the bridge node brings the bus, this package the meaning.
"""

from azimut_force_guide.protocol.assembly import COUNTER_MODULO, Sample, SampleAssembler, WheelSet
from azimut_force_guide.protocol.candump import LogFrame, format_frame, read_candump, write_candump
from azimut_force_guide.protocol.codec import AzimutCodec, DecodeError, default_dbc_path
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
