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

"""Stage 4: the admittance law V/F = 1 / (M s + D), discretised exactly (zero-order hold)."""

from __future__ import annotations

from dataclasses import dataclass
import math

__all__ = ['AdmittanceCoefficients', 'admittance_step']


@dataclass(frozen=True)
class AdmittanceCoefficients:
    """
    Per-step coefficients of the two first-order admittances.

    Attributes:
        pole_translation: a_t = exp(-D_t dt / M_t).
        pole_rotation: a_r = exp(-D_r dt / J).
        damping_translation: D_t, N s/m.
        damping_rotation: D_r, N m s/rad.

    """

    pole_translation: float
    pole_rotation: float
    damping_translation: float
    damping_rotation: float

    @classmethod
    def from_physical(
        cls,
        mass_kg: float,
        damping_n_s_per_m: float,
        inertia_kg_m2: float,
        damping_n_m_s_per_rad: float,
        dt_s: float,
    ) -> AdmittanceCoefficients:
        """Discretise the virtual mass/damping pair and inertia/damping pair for period dt_s."""
        return cls(
            pole_translation=math.exp(-damping_n_s_per_m * dt_s / mass_kg),
            pole_rotation=math.exp(-damping_n_m_s_per_rad * dt_s / inertia_kg_m2),
            damping_translation=damping_n_s_per_m,
            damping_rotation=damping_n_m_s_per_rad,
        )


def admittance_step(
    velocity_m_s: float,
    yaw_rate_rad_s: float,
    force_x_n: float,
    torque_z_nm: float,
    coefficients: AdmittanceCoefficients,
) -> tuple[float, float]:
    """
    Advance the admittance state by one period with the input held over it (ZOH).

    The exact solution of ``M dv/dt + D v = F`` over a period with F constant is
    ``v <- a v + (1 - a) F / D``, so the step response hits ``F / D (1 - exp(-D t / M))`` at
    every sample instant whatever the rate.

    Args:
        velocity_m_s: Current forward velocity v.
        yaw_rate_rad_s: Current yaw rate w.
        force_x_n: Applied force along x during the period.
        torque_z_nm: Applied torque about z during the period.
        coefficients: Discretised coefficients.

    Returns:
        The next (v, w).

    """
    a_t = coefficients.pole_translation
    a_r = coefficients.pole_rotation
    velocity_m_s = a_t * velocity_m_s + (1.0 - a_t) * force_x_n / coefficients.damping_translation
    yaw_rate_rad_s = (
        a_r * yaw_rate_rad_s + (1.0 - a_r) * torque_z_nm / coefficients.damping_rotation
    )
    return velocity_m_s, yaw_rate_rad_s
