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

"""A simulated person pushing the robot's handle at the rear, following a course."""

from __future__ import annotations

import collections
from dataclasses import dataclass
import math
import os

from azimut_force_guide.errors import ConfigError
import numpy as np

__all__ = ['Course', 'SimulatedUser', 'UserParams', 'load_course']


@dataclass(frozen=True)
class Course:
    """A polyline to follow, in the world frame."""

    name: str
    waypoints: np.ndarray
    start_yaw_rad: float
    obstacle: tuple[float, float, float] | None = None

    def look_ahead(self, point: np.ndarray, distance_m: float) -> np.ndarray:
        """Find the point ``distance_m`` along the course beyond the point's projection."""
        segments = list(zip(self.waypoints[:-1], self.waypoints[1:], strict=True))
        lengths = [float(np.linalg.norm(b - a)) for a, b in segments]
        best, best_s = math.inf, 0.0
        travelled = 0.0
        for (a, b), length in zip(segments, lengths, strict=True):
            t = np.clip(np.dot(point - a, b - a) / max(length**2, 1e-12), 0.0, 1.0)
            gap = float(np.linalg.norm(point - (a + t * (b - a))))
            if gap < best:
                best, best_s = gap, travelled + t * length
            travelled += length
        target_s = min(best_s + distance_m, travelled)
        for (a, b), length in zip(segments, lengths, strict=True):
            if target_s <= length:
                return a + (b - a) * (target_s / max(length, 1e-12))
            target_s -= length
        return self.waypoints[-1]


def load_course(path: str | os.PathLike) -> Course:
    """
    Read a course YAML (config/courses/*.yaml).

    Raises:
        ConfigError: Missing or malformed waypoints.

    """
    import yaml  # only to read course files: the simulation itself needs numpy only

    try:
        with open(path, encoding='utf-8') as handle:
            data = yaml.safe_load(handle)
    except (OSError, yaml.YAMLError) as error:
        raise ConfigError('course', f'cannot read {path}: {error}') from error
    points = np.asarray(data.get('waypoints', []), dtype=float) if isinstance(data, dict) else []
    if len(points) < 2 or points.ndim != 2 or points.shape[1] != 2:
        raise ConfigError('course', f'{path}: needs at least two [x, y] waypoints')
    obstacle = data.get('obstacle')
    return Course(
        name=str(data.get('name', os.path.basename(os.fspath(path)))),
        waypoints=points,
        start_yaw_rad=float(data.get('start_yaw_rad', 0.0)),
        obstacle=tuple(obstacle) if obstacle else None,
    )


@dataclass(frozen=True)
class UserParams:
    """
    How the simulated person pushes.

    Attributes:
        cruise_speed_m_s: Comfortable walking speed behind the robot.
        look_ahead_m: Pure-pursuit look-ahead distance.
        reaction_delay_s: Perception-to-action delay.
        max_force_n: Largest push.
        max_torque_nm: Largest twist.
        force_noise_n: Tremor of the push (standard deviation).
        torque_noise_nm: Tremor of the twist.
        goal_radius_m: Within this of the last waypoint the person brakes the robot ...
        hold_s: ... for this long, then lets go (done).

    """

    cruise_speed_m_s: float = 0.3
    look_ahead_m: float = 1.0
    reaction_delay_s: float = 0.2
    max_force_n: float = 40.0
    max_torque_nm: float = 20.0
    force_noise_n: float = 0.4
    torque_noise_nm: float = 0.08
    goal_radius_m: float = 0.5
    hold_s: float = 1.0


class SimulatedUser:
    """
    Pushes forward to hold a comfortable speed and twists to steer, late and imperfectly.

    A PI loop on speed gives the push (the robot's dead band and damping need a steady force),
    a pure-pursuit curvature times speed gives the wanted yaw rate and a PI loop on it the
    twist. The person acts on what they saw ``reaction_delay_s`` ago.
    """

    def __init__(self, course: Course, params: UserParams, step_s: float, seed: int = 1) -> None:
        """Ready to push, at rest."""
        self.course = course
        self.params = params
        self._step_s = step_s
        delay_steps = max(int(round(params.reaction_delay_s / step_s)), 1)
        self._seen: collections.deque = collections.deque(maxlen=delay_steps)
        self._rng = np.random.default_rng(seed)
        self._speed_integral = 0.0
        self._yaw_integral = 0.0
        self._force = 0.0
        self._torque = 0.0
        self._held_s = 0.0
        self.arrived = False
        self.done = False

    def wrench(self, pose: np.ndarray, velocity: np.ndarray) -> tuple[np.ndarray, float]:
        """Give the force (base_link, N) and torque (N m) the person applies now."""
        self._seen.append((pose.copy(), velocity.copy()))
        seen_pose, seen_velocity = self._seen[0]
        p = self.params
        goal = self.course.waypoints[-1]
        if self.done:
            return np.zeros(2), 0.0
        if self.arrived or np.linalg.norm(pose[:2] - goal) < p.goal_radius_m:
            return self._hold(velocity)
        target = self.course.look_ahead(seen_pose[:2], p.look_ahead_m)
        yaw = seen_pose[2]
        dx, dy = target - seen_pose[:2]
        ahead = math.cos(yaw) * dx + math.sin(yaw) * dy
        left = -math.sin(yaw) * dx + math.cos(yaw) * dy
        distance2 = max(ahead**2 + left**2, 1e-6)
        curvature = 2.0 * left / distance2
        speed = seen_velocity[0]
        # Slow down for sharp turns, as people do.
        wanted_speed = p.cruise_speed_m_s / (1.0 + 0.6 * abs(curvature))
        speed_error = wanted_speed - speed
        self._speed_integral = np.clip(self._speed_integral + speed_error * self._step_s, -8, 8)
        force = 25.0 * speed_error + 6.0 * self._speed_integral + 4.5
        wanted_yaw_rate = curvature * max(speed, 0.05)
        yaw_error = wanted_yaw_rate - seen_velocity[2]
        self._yaw_integral = np.clip(self._yaw_integral + yaw_error * self._step_s, -3, 3)
        torque = 60.0 * yaw_error + 10.0 * self._yaw_integral
        # Hands are smooth: first-order response (0.1 s) plus tremor.
        smooth = self._step_s / (0.1 + self._step_s)
        self._force += smooth * (force - self._force)
        self._torque += smooth * (torque - self._torque)
        push = np.clip(self._force + self._rng.normal(0, p.force_noise_n), 0.0, p.max_force_n)
        twist = np.clip(
            self._torque + self._rng.normal(0, p.torque_noise_nm),
            -p.max_torque_nm,
            p.max_torque_nm,
        )
        return np.array([push, 0.0]), float(twist)

    def release(self) -> None:
        """Hands off the handle for a moment: the push and its memory start again from zero."""
        self._speed_integral = 0.0
        self._yaw_integral = 0.0
        self._force = 0.0
        self._torque = 0.0

    def _hold(self, velocity: np.ndarray) -> tuple[np.ndarray, float]:
        # At the goal a person brakes the robot with the hands still on the handle (a damper),
        # then lets go and switches force guidance off (run_closed_loop, the simulator node):
        # the estimator also senses the robot's own inertia and steering scrub, and with no
        # hand to damp them a robot heavier than its virtual mass creeps.
        self.arrived = True
        p = self.params
        self._held_s += self._step_s
        if self._held_s >= p.hold_s:
            self.done = True
            return np.zeros(2), 0.0
        force = float(np.clip(-25.0 * velocity[0], -p.max_force_n, p.max_force_n))
        torque = float(np.clip(-60.0 * velocity[2], -p.max_torque_nm, p.max_torque_nm))
        smooth = self._step_s / (0.1 + self._step_s)
        self._force += smooth * (force - self._force)
        self._torque += smooth * (torque - self._torque)
        return np.array([self._force, 0.0]), float(self._torque)
