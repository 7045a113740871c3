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

"""The numbers a person wants after a trial, from plain arrays (numpy only)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    'GOAL_RADIUS_M',
    'MOVING_SPEED_M_S',
    'TrialSummary',
    'distance_to_polyline',
    'summarise',
]

# A trial reached its goal when the robot came this close to the course's end: where the
# simulated user stops walking, brakes and lets go (sim/user.py takes it from here).
GOAL_RADIUS_M = 0.5
# Slower than this the robot counts as standing still (the trial's time is the moving time).
MOVING_SPEED_M_S = 0.01


@dataclass(frozen=True)
class TrialSummary:
    """
    Summary of one trial.

    Attributes:
        reached_goal: Came within GOAL_RADIUS_M of the course's last point (None: no course);
            where the robot stops after the user let go there does not matter.
        time_s: From the first to the last sample in which the robot moved.
        path_length_m: Length of the driven path.
        mean_speed_m_s: path_length_m / time_s.
        max_course_error_m: Largest distance of the path from the course (None: no course).
        peak_push_n: Largest push force (magnitude in the plane).
        mean_push_n: Mean push force over the samples with a push.
        guide_faults: Faults of the force guide during the trial (None: unknown).

    """

    reached_goal: bool | None
    time_s: float
    path_length_m: float
    mean_speed_m_s: float
    max_course_error_m: float | None
    peak_push_n: float
    mean_push_n: float
    guide_faults: int | None = None

    def lines(self) -> list[str]:
        """Human-readable summary, one fact per line."""
        goal = {True: 'yes', False: 'NO', None: 'n/a (no course)'}[self.reached_goal]
        lines = [
            f'goal reached: {goal}; moving for {self.time_s:.1f} s',
            f'path {self.path_length_m:.2f} m, mean speed {self.mean_speed_m_s:.3f} m/s '
            "(the paper's users: 0.15 m/s)",
        ]
        if self.max_course_error_m is not None:
            lines.append(f'largest distance from the course {self.max_course_error_m:.2f} m')
        lines.append(f'push force: peak {self.peak_push_n:.1f} N, mean {self.mean_push_n:.1f} N')
        if self.guide_faults is not None:
            lines.append(f'force guide faults: {self.guide_faults}')
        return lines


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Shortest distance of each point (N, 2) to a polyline (K >= 2, 2)."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    a = polyline[:-1][None, :, :]
    ab = (polyline[1:] - polyline[:-1])[None, :, :]
    ap = points[:, None, :] - a
    t = np.clip(np.sum(ap * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-12), 0.0, 1.0)
    gap = ap - t[:, :, None] * ab
    return np.min(np.linalg.norm(gap, axis=2), axis=1)


def summarise(
    t_s: np.ndarray,
    xy_m: np.ndarray,
    push_n: np.ndarray,
    course_xy_m: np.ndarray | None = None,
    guide_faults: int | None = None,
) -> TrialSummary:
    """
    Summary of a trial from its samples.

    Args:
        t_s: Sample times (N,), increasing.
        xy_m: Robot position in the course's frame (N, 2).
        push_n: Push force magnitude at each sample (M,), any sampling.
        course_xy_m: The course's polyline (K, 2), or None.
        guide_faults: Force-guide fault count, if known.

    """
    t_s = np.asarray(t_s, dtype=float)
    xy_m = np.asarray(xy_m, dtype=float).reshape(-1, 2)
    push_n = np.asarray(push_n, dtype=float).ravel()
    peak = float(push_n.max()) if push_n.size else 0.0
    pushing = push_n[push_n > 0.0]
    mean_push = float(pushing.mean()) if pushing.size else 0.0
    if len(t_s) < 2:
        return TrialSummary(None, 0.0, 0.0, 0.0, None, peak, mean_push, guide_faults)
    steps = np.linalg.norm(np.diff(xy_m, axis=0), axis=1)
    speed = steps / np.maximum(np.diff(t_s), 1e-9)
    moving = np.flatnonzero(speed > MOVING_SPEED_M_S)
    duration = float(t_s[moving[-1] + 1] - t_s[moving[0]]) if moving.size else 0.0
    path = float(steps.sum())
    reached = error = None
    if course_xy_m is not None and len(course_xy_m) >= 2:
        course_xy_m = np.asarray(course_xy_m, dtype=float)
        closest = float(np.min(np.linalg.norm(xy_m - course_xy_m[-1], axis=1)))
        reached = closest < GOAL_RADIUS_M
        error = float(distance_to_polyline(xy_m, course_xy_m).max())
    return TrialSummary(
        reached_goal=reached,
        time_s=duration,
        path_length_m=path,
        mean_speed_m_s=path / duration if duration > 0 else 0.0,
        max_course_error_m=error,
        peak_push_n=peak,
        mean_push_n=mean_push,
        guide_faults=guide_faults,
    )
