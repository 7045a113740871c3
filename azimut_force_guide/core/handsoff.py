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
Hands-off detection: nobody holds the handle, so the robot must stop, not coast.

With no hand on the handle the admittance's own dynamics (M_t / D_t = 1.1 s with the paper's
values) let the robot coast, and anything the compensation leaves (scrub, a lateral force)
drives it. When the compensated wrench stays below a small force and torque for a while the
input is taken as zero and a high damping brings the robot to rest; a wrench above a larger
threshold (hysteresis, so that noise does not toggle it) for a shorter while hands control
back. The hands-on delay keeps the braking robot's own transients (what the compensation
leaves of them when the DEA lag is not the assumed one) from re-engaging it. A robot with a
handle-contact switch gives the answer directly.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ['HandsOffState', 'HandsOffThresholds', 'hands_off_step']


@dataclass(frozen=True)
class HandsOffThresholds:
    """
    When the handle counts as free, and when as held again.

    Attributes:
        off_force_n: The force stays below this ...
        off_torque_nm: ... and the torque below this ...
        off_time_s: ... for this long: hands off.
        on_force_n: A force above this (or ...
        on_torque_nm: ... a torque above this) ...
        on_time_s: ... for this long is a hand again (0: at once).
        explained_rate: While only the inertia band makes the wrench quiet (the lightest
            robot's reading is not), the quiet time runs at this rate: a light push while the
            robot slows down looks like a payload's inertia, so it must last longer to count.

    """

    off_force_n: float
    off_torque_nm: float
    off_time_s: float
    on_force_n: float
    on_torque_nm: float
    on_time_s: float = 0.0
    explained_rate: float = 1.0


@dataclass(frozen=True)
class HandsOffState:
    """
    Detector state.

    Attributes:
        hands_off: The handle is free.
        quiet_s: How long the wrench has been below the off thresholds.
        loud_s: How long it has been above the on thresholds.

    """

    hands_off: bool = True
    quiet_s: float = 0.0
    loud_s: float = 0.0


def hands_off_step(
    state: HandsOffState,
    force_n: float,
    torque_nm: float,
    dt_s: float,
    thresholds: HandsOffThresholds,
    handle_contact: bool | None = None,
    explained: bool = False,
) -> HandsOffState:
    """
    Advance the detector by one sample.

    Args:
        state: The previous state.
        force_n: Compensated force along x (the user's estimated push), N.
        torque_nm: Compensated torque about z, N m.
        dt_s: Sample period, s.
        thresholds: The thresholds.
        handle_contact: A handle switch's reading; when given it decides alone.
        explained: The wrench is quiet only thanks to the inertia band.

    Returns:
        The new state.

    """
    if handle_contact is not None:
        return HandsOffState(not handle_contact)
    force, torque = abs(force_n), abs(torque_nm)
    if force > thresholds.on_force_n or torque > thresholds.on_torque_nm:
        loud_s = state.loud_s + dt_s
        return HandsOffState(state.hands_off and loud_s < thresholds.on_time_s, 0.0, loud_s)
    if force < thresholds.off_force_n and torque < thresholds.off_torque_nm:
        quiet_s = state.quiet_s + dt_s * (thresholds.explained_rate if explained else 1.0)
        return HandsOffState(state.hands_off or quiet_s >= thresholds.off_time_s, quiet_s)
    return HandsOffState(state.hands_off)
