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
Wheel joints and odometry from the WHEEL_STATE and STEER_STATE frames of each sample.

The int32 encoders wrap: the shortest signed difference between two readings is the motion.
The chassis twist of a sample is fitted to its eight wheel measurements (core/odometry.py) and
integrated over the robot's own sample clock: the motion between two samples lasts their
counter difference over rate_hz, whatever the bus and the OS did to the receive times.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

from azimut_force_guide.core.geometry import NUM_WHEELS, RobotGeometry
from azimut_force_guide.core.odometry import fit_chassis_twist, integrate_pose, Pose2D, TwistFit
from azimut_force_guide.protocol.assembly import COUNTER_MODULO, Sample, WheelSet

__all__ = ['encoder_advance', 'OdometryUpdate', 'WheelOdometry']

_INT32_SPAN = 2**32
# Longest run of lost samples the odometry bridges (the twist is assumed constant over it).
_MAX_GAP_SAMPLES = 5


def encoder_advance(counts: Sequence[int], last_counts: Sequence[int]) -> list[int]:
    """Give each encoder's signed advance between two readings (int32 counts that wrap)."""
    half = _INT32_SPAN // 2
    return [
        (count - last + half) % _INT32_SPAN - half
        for count, last in zip(counts, last_counts, strict=True)
    ]


@dataclass(frozen=True)
class OdometryUpdate:
    """The chassis twist fitted to one sample's wheels, and the integrated pose."""

    stamp_s: float
    fit: TwistFit
    pose: Pose2D


class WheelOdometry:
    """
    Encoder unwrapping, wheel joint rates and the integrated chassis pose.

    Args:
        geometry: The wheels' positions and contact offsets.
        rate_hz: The robot's sample rate (the clock of the integration).
        wheel_radius_m: Turns wheel speeds (m/s) into joint rates (rad/s).
        encoder_counts_per_rev: Encoder counts per wheel revolution.

    """

    def __init__(
        self,
        geometry: RobotGeometry,
        rate_hz: float,
        wheel_radius_m: float,
        encoder_counts_per_rev: int,
    ) -> None:
        self._geometry = geometry
        self._period_s = 1.0 / rate_hz
        self._wheel_radius_m = wheel_radius_m
        self._rad_per_count = 2.0 * math.pi / encoder_counts_per_rev
        self._raw: list[int] | None = None
        self._wheels: WheelSet | None = None
        self._integrated_counter: int | None = None
        # Plain floats: they go into every sample the control path hands on (see take()).
        self.position_rad: tuple[float, ...] = (0.0,) * NUM_WHEELS
        self.velocity_rad_s: tuple[float, ...] = (0.0,) * NUM_WHEELS
        self.pose = Pose2D()

    @property
    def wheels(self) -> WheelSet | None:
        """Give the latest complete wheel set."""
        return self._wheels

    def take(self, wheels: WheelSet) -> None:
        """Take a complete wheel set: unwrap the encoders, update the joint rates."""
        if wheels is self._wheels:
            return
        # In plain floats and ints, four wheels at a time: numpy's per-call cost is larger
        # than the arithmetic, and the bus thread does this for every wheel set.
        raw = [w.encoder_counts for w in wheels.wheels]
        if self._raw is not None:
            step = self._rad_per_count
            self.position_rad = tuple(
                p + a * step
                for p, a in zip(self.position_rad, encoder_advance(raw, self._raw), strict=True)
            )
        self._raw = raw
        radius = self._wheel_radius_m
        self.velocity_rad_s = tuple(w.wheel_speed_m_s / radius for w in wheels.wheels)
        self._wheels = wheels

    def update(self, sample: Sample, wheels: WheelSet) -> OdometryUpdate | None:
        """Fit and integrate a sample whose wheel set is in (None if it already was)."""
        if self._integrated_counter == sample.counter:
            return None
        steer = sample.steer
        fit = fit_chassis_twist(
            [s.steer_angle_rad for s in steer],
            [s.steer_rate_rad_s for s in steer],
            [w.wheel_speed_m_s for w in wheels.wheels],
            self._geometry,
        )
        if self._integrated_counter is not None:
            # A gap of more than a few lost samples is a silence, not motion that can be
            # reconstructed: it is not integrated.
            periods = (sample.counter - self._integrated_counter) % COUNTER_MODULO
            if 0 < periods <= _MAX_GAP_SAMPLES:
                self.pose = integrate_pose(self.pose, fit.twist, periods * self._period_s)
        self._integrated_counter = sample.counter
        return OdometryUpdate(max(sample.stamp_s, wheels.stamp_s), fit, self.pose)

    def restart(self) -> None:
        """Start afresh (the link went down): no integration across the outage (pose kept)."""
        self._integrated_counter = None
