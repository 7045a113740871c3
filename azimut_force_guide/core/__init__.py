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
The force-guide algorithm, free of ROS: arrays and frozen dataclasses in, the same out.

Imports only the standard library, numpy and scipy (a test checks it), so it runs in the
offline replay, the simulator and the benchmarks exactly as in the node.
"""

from azimut_force_guide.core.admittance import admittance_step, AdmittanceCoefficients
from azimut_force_guide.core.deadzone import dead_zone
from azimut_force_guide.core.geometry import NUM_WHEELS, RobotGeometry, WHEEL_NAMES
from azimut_force_guide.core.icr import icr_to_twist, IcrPoint, twist_to_icr
from azimut_force_guide.core.kinematics import fold_steer_angle, wheel_setpoints, WheelSetpoints
from azimut_force_guide.core.lowpass import design_chebyshev_sos, SosFilterBank
from azimut_force_guide.core.mode1 import clamp_to_mode1
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.core.pipeline import ForceGuidePipeline, StepResult
from azimut_force_guide.core.velocity_ratio import axis_speed_per_rate, max_rate, velocity_ratio
from azimut_force_guide.core.wrench import applied_wrench, AppliedWrench

__all__ = [
    'NUM_WHEELS',
    'WHEEL_NAMES',
    'AdmittanceCoefficients',
    'AppliedWrench',
    'ForceGuidePipeline',
    'IcrPoint',
    'PipelineParams',
    'RobotGeometry',
    'SosFilterBank',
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
