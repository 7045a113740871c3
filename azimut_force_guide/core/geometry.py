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

"""Robot geometry of AZIMUT-3 in base_link (REP-103: x forward, y left, z up)."""

from __future__ import annotations

from dataclasses import dataclass, field
import math

from azimut_force_guide.errors import ConfigError
from azimut_force_guide.parameter_fields import check_fields, parameter
import numpy as np

__all__ = ['NUM_WHEELS', 'RobotGeometry', 'WHEEL_NAMES', 'WHEEL_ORDER', 'WheelEncoders']

NUM_WHEELS = 4
WHEEL_NAMES = ('front_left', 'rear_left', 'rear_right', 'front_right')
WHEEL_ORDER = ', '.join(WHEEL_NAMES)


def _four_finite(name: str, values: tuple[float, ...]) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.shape != (NUM_WHEELS,):
        raise ConfigError(name, f'needs exactly {NUM_WHEELS} values, got {len(values)}')
    if not np.all(np.isfinite(array)):
        raise ConfigError(name, f'values must be finite, got {list(values)}')
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class RobotGeometry:
    """
    Positions of the four steering axes and the signed wheel contact offsets.

    Wheels are indexed 0..3 = front_left, rear_left, rear_right, front_right. Wheel i touches
    the ground at ``p_i + wheel_contact_offset_m[i] * n_i`` where ``n_i`` is its rolling
    direction turned +90 deg.

    The defaults are AZIMUT-3's (IntRoLab IRL-1 URDF). Each field is a ROS parameter: its
    declaration says what it is (parameter_fields.py).
    """

    wheel_x_m: tuple[float, ...] = parameter(
        (0.18195, -0.18195, -0.18195, 0.18195),
        f'x of the steering axes in base_link, m ({WHEEL_ORDER})',
        -5.0,
        5.0,
        read_only=True,
        length=NUM_WHEELS,
    )
    wheel_y_m: tuple[float, ...] = parameter(
        (0.18195, 0.18195, -0.18195, -0.18195),
        f'y of the steering axes in base_link, m ({WHEEL_ORDER})',
        -5.0,
        5.0,
        read_only=True,
        length=NUM_WHEELS,
    )
    wheel_contact_offset_m: tuple[float, ...] = parameter(
        (0.0875, 0.0875, -0.0875, -0.0875),
        'Signed offset d_i of each wheel contact along n_i from its steering axis, m; '
        'non-zero (the DEA torque is the ground force times this lever arm)',
        -1.0,
        1.0,
        read_only=True,
        length=NUM_WHEELS,
    )
    x: np.ndarray = field(init=False, repr=False, compare=False)
    y: np.ndarray = field(init=False, repr=False, compare=False)
    d: np.ndarray = field(init=False, repr=False, compare=False)
    axes_m: tuple[tuple[float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Check the declarations, then that the wheels are four distinct, offset ones."""
        for name in ('wheel_x_m', 'wheel_y_m', 'wheel_contact_offset_m'):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        check_fields(self)
        x = _four_finite('wheel_x_m', self.wheel_x_m)
        y = _four_finite('wheel_y_m', self.wheel_y_m)
        d = _four_finite('wheel_contact_offset_m', self.wheel_contact_offset_m)
        if np.any(np.abs(d) < 1e-6):
            raise ConfigError(
                'wheel_contact_offset_m',
                'every offset must be non-zero (|d| >= 1e-6 m), got '
                f'{list(self.wheel_contact_offset_m)}',
            )
        points = list(zip(self.wheel_x_m, self.wheel_y_m, strict=True))
        for i in range(NUM_WHEELS):
            for j in range(i + 1, NUM_WHEELS):
                if math.dist(points[i], points[j]) < 1e-3:
                    raise ConfigError(
                        'wheel_x_m', f'wheels {i} and {j} are at the same place {points[i]}'
                    )
        object.__setattr__(self, 'x', x)
        object.__setattr__(self, 'y', y)
        object.__setattr__(self, 'd', d)
        # (x, y) of each axis as plain floats, for the per-sample arithmetic.
        object.__setattr__(self, 'axes_m', tuple(points))


@dataclass(frozen=True)
class WheelEncoders:
    """
    The wheels' size and encoder resolution: the bridge's odometry and the simulated robot.

    AZIMUT-3's wheels are 6 in across; the encoders give 60000 counts per wheel revolution.
    """

    wheel_radius_m: float = parameter(
        0.0762,
        'Wheel radius, m: wheel speed (m/s on CAN) -> wheel joint velocity (rad/s)',
        0.01,
        1.0,
        read_only=True,
    )
    encoder_counts_per_rev: int = parameter(
        60000, 'Wheel encoder counts per wheel revolution', 1, 1 << 30, read_only=True
    )

    def __post_init__(self) -> None:
        """Check each value against its declaration."""
        check_fields(self)
