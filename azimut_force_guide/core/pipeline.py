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

"""The force-guide pipeline of force-guide-pipeline.md, one sample at a time."""

from __future__ import annotations

from dataclasses import dataclass

from azimut_force_guide.core.admittance import admittance_step, AdmittanceCoefficients
from azimut_force_guide.core.deadzone import dead_zone
from azimut_force_guide.core.geometry import NUM_WHEELS
from azimut_force_guide.core.icr import twist_to_icr
from azimut_force_guide.core.lowpass import ChebyshevFilterBank, design_chebyshev_sos
from azimut_force_guide.core.mode1 import clamp_to_mode1
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.core.velocity_ratio import max_rate, velocity_ratio
from azimut_force_guide.core.wrench import applied_wrench, AppliedWrench
import numpy as np

__all__ = ['ForceGuidePipeline', 'StepResult']


@dataclass(frozen=True)
class StepResult:
    """
    Every intermediate of one pipeline step (the columns of the replay CSV, and flags).

    Attributes:
        torque_nm: Raw DEA torques tau, shape (4,).
        steer_angle_rad: Measured steer angles beta, shape (4,).
        filtered_torque_nm: Dead-zoned, low-passed torques tau_f, shape (4,).
        wrench: Reconstructed applied wrench.
        velocity_m_s: Forward velocity v after the Mode-1 clamp and saturation.
        yaw_rate_rad_s: Yaw rate w after the Mode-1 clamp and saturation.
        icr_x: X of the command.
        icr_z: Z of the command (>= 0).
        rho_m: X / Z (+inf for a straight line).
        gamma_rad: 0 or pi.
        velocity_ratio: p in [-1, 1] (before CAN quantisation).
        mode1_clamped: The Mode-1 clamp limited the yaw rate this step.
        saturated: The wheel-speed limit scaled the twist down this step.

    """

    torque_nm: np.ndarray
    steer_angle_rad: np.ndarray
    filtered_torque_nm: np.ndarray
    wrench: AppliedWrench
    velocity_m_s: float
    yaw_rate_rad_s: float
    icr_x: float
    icr_z: float
    rho_m: float
    gamma_rad: float
    velocity_ratio: float
    mode1_clamped: bool
    saturated: bool


class ForceGuidePipeline:
    """
    Stateful pipeline: filter state, admittance state (v, w) and the held ICR.

    It is not thread-safe; a node calls it from one callback group.
    """

    def __init__(self, params: PipelineParams) -> None:
        """Build the pipeline in its initial state (zero filter state, at rest, X = 1, Z = 0)."""
        self._params = params
        self._filters = ChebyshevFilterBank(self._design(params), NUM_WHEELS)
        self._coefficients = self._discretise(params)
        self._deadzoned = np.zeros(NUM_WHEELS)
        self.reset()

    @property
    def params(self) -> PipelineParams:
        """Parameters in force."""
        return self._params

    @property
    def state(self) -> tuple[float, float]:
        """Admittance velocity v and yaw rate w."""
        return self._velocity_m_s, self._yaw_rate_rad_s

    def reset(self) -> None:
        """Zero the filters and the admittance state, re-centre the held ICR (X = 1, Z = 0)."""
        self._filters.reset()
        self._velocity_m_s = 0.0
        self._yaw_rate_rad_s = 0.0
        self._icr_x = 1.0
        self._icr_z = 0.0

    def stop_motion(self) -> None:
        """Zero the admittance state (v, w), keeping the filters and the held ICR."""
        self._velocity_m_s = 0.0
        self._yaw_rate_rad_s = 0.0

    def reconfigure(self, params: PipelineParams) -> None:
        """
        Apply new parameters between two samples, keeping the motion continuous.

        A new filter design starts from the current output (no jump); new masses or dampings
        keep the current velocity; the state is then brought back within the new limits by the
        next step's clamp and saturation.
        """
        if self._design_key(params) != self._design_key(self._params):
            self._filters.redesign(self._design(params))
        self._coefficients = self._discretise(params)
        self._params = params

    def step(self, torque_nm: np.ndarray, steer_angle_rad: np.ndarray) -> StepResult:
        """
        Run stages 1-7 on one complete sample.

        Args:
            torque_nm: DEA torques tau of the four wheels, N m, shape (4,).
            steer_angle_rad: Steer angles beta of the same sample, rad, shape (4,).

        Returns:
            The command and every intermediate.

        """
        params = self._params
        torque_nm = np.array(torque_nm, dtype=float)
        steer_angle_rad = np.array(steer_angle_rad, dtype=float)
        dead_zone(torque_nm, params.torque_deadband_nm, out=self._deadzoned)
        filtered = self._filters.step(self._deadzoned)
        wrench = applied_wrench(filtered, steer_angle_rad, params.geometry)
        velocity, yaw_rate = admittance_step(
            self._velocity_m_s,
            self._yaw_rate_rad_s,
            wrench.force_x_n,
            wrench.torque_z_nm,
            self._coefficients,
        )
        yaw_rate, clamped = clamp_to_mode1(velocity, yaw_rate, params.min_icr_distance_m)
        icr = twist_to_icr(velocity, yaw_rate, self._icr_x, self._icr_z)
        ratio, scale = velocity_ratio(
            icr.rate, max_rate(icr.icr_x, icr.icr_z, params.max_wheel_speed_m_s, params.geometry)
        )
        saturated = scale != 1.0
        if saturated:
            velocity *= scale
            yaw_rate *= scale
        self._velocity_m_s, self._yaw_rate_rad_s = velocity, yaw_rate
        self._icr_x, self._icr_z = icr.icr_x, icr.icr_z
        return StepResult(
            torque_nm=torque_nm,
            steer_angle_rad=steer_angle_rad,
            filtered_torque_nm=filtered,
            wrench=wrench,
            velocity_m_s=velocity,
            yaw_rate_rad_s=yaw_rate,
            icr_x=icr.icr_x,
            icr_z=icr.icr_z,
            rho_m=icr.rho_m,
            gamma_rad=icr.gamma_rad,
            velocity_ratio=ratio,
            mode1_clamped=clamped,
            saturated=saturated,
        )

    @staticmethod
    def _design_key(params: PipelineParams) -> tuple[float, ...]:
        return (
            params.filter_order,
            params.filter_ripple_db,
            params.filter_cutoff_hz,
            params.rate_hz,
        )

    @staticmethod
    def _design(params: PipelineParams) -> np.ndarray:
        return design_chebyshev_sos(
            params.filter_order, params.filter_ripple_db, params.filter_cutoff_hz, params.rate_hz
        )

    @staticmethod
    def _discretise(params: PipelineParams) -> AdmittanceCoefficients:
        return AdmittanceCoefficients.from_physical(
            params.translational_mass_kg,
            params.translational_damping_n_s_per_m,
            params.rotational_inertia_kg_m2,
            params.rotational_damping_n_m_s_per_rad,
            params.dt_s,
        )
