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
import numpy as np

__all__ = [
    'DEFAULT_CONTACT_OFFSET_M',
    'DEFAULT_WHEEL_X_M',
    'DEFAULT_WHEEL_Y_M',
    'NUM_WHEELS',
    'RobotGeometry',
    'WHEEL_NAMES',
]

NUM_WHEELS = 4
WHEEL_NAMES = ('front_left', 'rear_left', 'rear_right', 'front_right')

# IntRoLab IRL-1 URDF values (see force-guide-pipeline.md).
DEFAULT_WHEEL_X_M = (0.18195, -0.18195, -0.18195, 0.18195)
DEFAULT_WHEEL_Y_M = (0.18195, 0.18195, -0.18195, -0.18195)
DEFAULT_CONTACT_OFFSET_M = (0.0875, 0.0875, -0.0875, -0.0875)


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

    Attributes:
        wheel_x_m: x of each steering axis in base_link, m.
        wheel_y_m: y of each steering axis in base_link, m.
        wheel_contact_offset_m: signed offset d_i of each contact point along n_i, m (never
            zero: the DEA torque is the ground force times this lever arm).

    """

    wheel_x_m: tuple[float, ...] = DEFAULT_WHEEL_X_M
    wheel_y_m: tuple[float, ...] = DEFAULT_WHEEL_Y_M
    wheel_contact_offset_m: tuple[float, ...] = DEFAULT_CONTACT_OFFSET_M
    x: np.ndarray = field(init=False, repr=False, compare=False)
    y: np.ndarray = field(init=False, repr=False, compare=False)
    d: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ('wheel_x_m', 'wheel_y_m', 'wheel_contact_offset_m'):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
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
