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
Pipeline parameters, validated once on construction.

Field names are the ROS parameter names of force-guide-pipeline.md, so a parameter file, a node's
declared parameters and this dataclass speak the same words.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.errors import ConfigError

__all__ = ['MAX_FILTER_ORDER', 'PipelineParams']

# Above this the 100 Hz Chebyshev design is numerically fragile and the group delay useless.
MAX_FILTER_ORDER = 10


def _require_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ConfigError(name, f'must be a finite number > 0, got {value!r}')


@dataclass(frozen=True)
class PipelineParams:
    """
    Every parameter of the force-guide pipeline (units in the names).

    Attributes:
        rate_hz: Control rate = robot sample rate; dt = 1 / rate_hz.
        torque_deadband_nm: Dead-zone half width on the DEA torques (stage 1).
        filter_order: Order N of the Chebyshev type I low-pass (stage 2).
        filter_ripple_db: Pass-band ripple of the low-pass (stage 2).
        filter_cutoff_hz: Pass-band edge of the low-pass (stage 2); below rate_hz / 2.
        translational_mass_kg: Virtual mass M_t of the admittance.
        translational_damping_n_s_per_m: Virtual damping D_t.
        rotational_inertia_kg_m2: Virtual yaw inertia J.
        rotational_damping_n_m_s_per_rad: Virtual yaw damping D_r.
        min_icr_distance_m: rho_min, nearest allowed ICR on the y axis (Mode 1).
        max_wheel_speed_m_s: Speed of the fastest steering axis at velocity ratio 1.
        geometry: Wheel positions and contact offsets.

    """

    rate_hz: float = 100.0
    torque_deadband_nm: float = 0.1
    filter_order: int = 4
    filter_ripple_db: float = 0.5
    filter_cutoff_hz: float = 5.0
    translational_mass_kg: float = 10.0
    translational_damping_n_s_per_m: float = 9.0
    rotational_inertia_kg_m2: float = 5.0
    rotational_damping_n_m_s_per_rad: float = 30.0
    min_icr_distance_m: float = 0.5
    max_wheel_speed_m_s: float = 0.5
    geometry: RobotGeometry = field(default_factory=RobotGeometry)

    def __post_init__(self) -> None:
        for name in (
            'rate_hz',
            'filter_ripple_db',
            'filter_cutoff_hz',
            'translational_mass_kg',
            'translational_damping_n_s_per_m',
            'rotational_inertia_kg_m2',
            'rotational_damping_n_m_s_per_rad',
            'min_icr_distance_m',
            'max_wheel_speed_m_s',
        ):
            _require_positive(name, getattr(self, name))
        if not (math.isfinite(self.torque_deadband_nm) and self.torque_deadband_nm >= 0.0):
            raise ConfigError(
                'torque_deadband_nm',
                f'must be a finite number >= 0, got {self.torque_deadband_nm!r}',
            )
        if isinstance(self.filter_order, bool) or not isinstance(self.filter_order, int):
            raise ConfigError('filter_order', f'must be an integer, got {self.filter_order!r}')
        if not 1 <= self.filter_order <= MAX_FILTER_ORDER:
            raise ConfigError(
                'filter_order', f'must be in 1..{MAX_FILTER_ORDER}, got {self.filter_order}'
            )
        nyquist_hz = self.rate_hz / 2.0
        if self.filter_cutoff_hz >= nyquist_hz:
            raise ConfigError(
                'filter_cutoff_hz',
                f'{self.filter_cutoff_hz} Hz must be below the Nyquist frequency rate_hz / 2 = '
                f'{nyquist_hz} Hz',
            )
        if not isinstance(self.geometry, RobotGeometry):
            raise ConfigError('', f'geometry must be a RobotGeometry, got {self.geometry!r}')

    @property
    def dt_s(self) -> float:
        """Nominal control period, s."""
        return 1.0 / self.rate_hz
