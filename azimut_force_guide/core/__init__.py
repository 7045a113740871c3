"""The force-guide algorithm, free of ROS: arrays and frozen dataclasses in, the same out.

Imports only the standard library, numpy and scipy (a test checks it), so it runs in the
offline replay, the simulator and the benchmarks exactly as in the node.
"""

from azimut_force_guide.core.admittance import AdmittanceCoefficients, admittance_step
from azimut_force_guide.core.deadzone import dead_zone
from azimut_force_guide.core.geometry import NUM_WHEELS, WHEEL_NAMES, RobotGeometry
from azimut_force_guide.core.icr import IcrPoint, icr_to_twist, twist_to_icr
from azimut_force_guide.core.kinematics import WheelSetpoints, fold_steer_angle, wheel_setpoints
from azimut_force_guide.core.lowpass import ChebyshevFilterBank, design_chebyshev_sos
from azimut_force_guide.core.mode1 import clamp_to_mode1
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.core.pipeline import ForceGuidePipeline, StepResult
from azimut_force_guide.core.velocity_ratio import axis_speed_per_rate, max_rate, velocity_ratio
from azimut_force_guide.core.wrench import AppliedWrench, applied_wrench

__all__ = [
    'NUM_WHEELS',
    'WHEEL_NAMES',
    'AdmittanceCoefficients',
    'AppliedWrench',
    'ChebyshevFilterBank',
    'ForceGuidePipeline',
    'IcrPoint',
    'PipelineParams',
    'RobotGeometry',
    'StepResult',
    'WheelSetpoints',
    'admittance_step',
    'applied_wrench',
    'axis_speed_per_rate',
    'clamp_to_mode1',
    'dead_zone',
    'design_chebyshev_sos',
    'fold_steer_angle',
    'icr_to_twist',
    'max_rate',
    'twist_to_icr',
    'velocity_ratio',
    'wheel_setpoints',
]
