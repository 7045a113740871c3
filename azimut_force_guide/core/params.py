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
from azimut_force_guide.core.lowpass import CHEBYSHEV, FILTER_TYPES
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
        filter_type: 'chebyshev' (the paper's; filter_ripple_db applies) or 'butterworth'
            (filter_cutoff_hz is then the -3 dB frequency).
        torque_tare_samples: Samples averaged at enable as the DEAs' standing offsets, which
            are subtracted from then on (0: no tare). The input is held at zero meanwhile.
        torque_tare_limit_nm: Largest tare per wheel (a friction-sized offset, so that a hand
            on the handle at enable is not tared away).
        compensation_mass_min_kg: Lightest plausible robot mass M_min (the empty robot): the
            admittance's input is compensated by it (0 with compensation_mass_max_kg 0: no
            translational compensation).
        compensation_mass_max_kg: Heaviest plausible robot mass M_max (with its payload): the
            hands-off detection explains away the inertia of any mass in [M_min, M_max].
        compensation_inertia_min_kg_m2: Lightest plausible yaw inertia J_min (the same for
            the yaw).
        compensation_inertia_max_kg_m2: Heaviest plausible yaw inertia J_max (0: no yaw
            compensation).
        compensation_band_in_admittance: Feed the admittance the band's closest-to-zero
            wrench too, instead of the M_min-compensated one (an option measured and not
            recommended: it hides pushes while the robot slows down).
        compensation_lag_s: First-order lag applied to the odometry accelerations so that they
            are delayed like the DEA torques (the elastic element's time constant, less the
            half sample the wheel speeds lag by).
        hands_off_force_n: Hands-off detection: the compensated force stays below this ...
            (0: no detection).
        hands_off_torque_nm: ... and the torque below this ...
        hands_off_time_s: ... for this long: the handle is free, the input is zero and the
            hands-off dampings apply.
        hands_on_force_n: A force above this is a hand again, at once (hysteresis).
        hands_on_torque_nm: A torque above this is a hand again ...
        hands_on_time_s: ... once it has lasted this long (0: at once).
        hands_off_explained_rate: While only the inertia band (not the lightest robot's
            compensation) makes the wrench quiet, the hands-off time runs at this rate (1: as
            fast): a light push while the robot slows looks like a payload's inertia.
        hands_off_lag_max_s: With the inertia compensation, the hands-off detection explains
            away what the band can with the accelerations delayed by compensation_lag_s or by
            this (the DEA lag is not known exactly; 0: compensation_lag_s only).
        hands_off_yaw_reading_nm_s_per_rad: The hands-off detection also explains away a
            torque reading of up to this times the odometry's yaw rate, in its direction: the
            tyres' lateral forces that turn a robot in Mode 1 are invisible to the DEAs, the
            scrub they overcome is not, so a yawing robot reads as twisted along its yaw
            (0: not; needs the wheel measurements).
        hands_off_damping_n_s_per_m: Translational damping while the handle is free.
        hands_off_rotational_damping_n_m_s_per_rad: Yaw damping while the handle is free.
        hands_off_deceleration_m_s2: Largest deceleration while the handle is free (0: as the
            damping gives). A bounded braking keeps the payload's inertia, which the detection
            must explain away, within (M_max - M_min) times it.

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
    filter_type: str = CHEBYSHEV
    torque_tare_samples: int = 0
    torque_tare_limit_nm: float = 0.15
    compensation_mass_min_kg: float = 0.0
    compensation_mass_max_kg: float = 0.0
    compensation_inertia_min_kg_m2: float = 0.0
    compensation_inertia_max_kg_m2: float = 0.0
    compensation_band_in_admittance: bool = False
    compensation_lag_s: float = 0.02
    hands_off_force_n: float = 0.0
    hands_off_torque_nm: float = 0.6
    hands_off_time_s: float = 0.3
    hands_on_force_n: float = 3.0
    hands_on_torque_nm: float = 1.2
    hands_on_time_s: float = 0.0
    hands_off_explained_rate: float = 1.0
    hands_off_lag_max_s: float = 0.0
    hands_off_yaw_reading_nm_s_per_rad: float = 0.0
    hands_off_damping_n_s_per_m: float = 90.0
    hands_off_rotational_damping_n_m_s_per_rad: float = 90.0
    hands_off_deceleration_m_s2: float = 0.0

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
        self._check_new_stages()

    def _check_new_stages(self) -> None:
        if self.filter_type not in FILTER_TYPES:
            raise ConfigError(
                'filter_type',
                f'must be one of {", ".join(FILTER_TYPES)}, got {self.filter_type!r}',
            )
        if (
            isinstance(self.torque_tare_samples, bool)
            or not isinstance(self.torque_tare_samples, int)
            or self.torque_tare_samples < 0
        ):
            raise ConfigError(
                'torque_tare_samples', f'must be an integer >= 0, got {self.torque_tare_samples!r}'
            )
        for name in (
            'torque_tare_limit_nm',
            'compensation_mass_min_kg',
            'compensation_mass_max_kg',
            'compensation_inertia_min_kg_m2',
            'compensation_inertia_max_kg_m2',
            'compensation_lag_s',
            'hands_off_force_n',
            'hands_off_torque_nm',
            'hands_off_time_s',
            'hands_on_time_s',
            'hands_off_explained_rate',
            'hands_off_lag_max_s',
            'hands_off_yaw_reading_nm_s_per_rad',
            'hands_off_deceleration_m_s2',
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(name, f'must be a finite number >= 0, got {value!r}')
        for name in (
            'hands_on_force_n',
            'hands_on_torque_nm',
            'hands_off_damping_n_s_per_m',
            'hands_off_rotational_damping_n_m_s_per_rad',
        ):
            _require_positive(name, getattr(self, name))
        for low, high in (
            ('compensation_mass_min_kg', 'compensation_mass_max_kg'),
            ('compensation_inertia_min_kg_m2', 'compensation_inertia_max_kg_m2'),
        ):
            if getattr(self, low) > getattr(self, high):
                raise ConfigError(
                    low, f'{getattr(self, low)} must not exceed {high} = {getattr(self, high)}'
                )
        if self.hands_off_force_n > 0.0 and (
            self.hands_on_force_n < self.hands_off_force_n
            or self.hands_on_torque_nm < self.hands_off_torque_nm
        ):
            raise ConfigError(
                'hands_on_force_n',
                'the hands-on thresholds must not be below the hands-off ones (hysteresis)',
            )

    @property
    def compensates_inertia(self) -> bool:
        """Tell whether the inertia compensation is on (translation, yaw or both)."""
        return self.compensation_mass_max_kg > 0.0 or self.compensation_inertia_max_kg_m2 > 0.0

    @property
    def detects_hands_off(self) -> bool:
        """Tell whether the hands-off detection is on."""
        return self.hands_off_force_n > 0.0

    @property
    def dt_s(self) -> float:
        """Nominal control period, s."""
        return 1.0 / self.rate_hz
