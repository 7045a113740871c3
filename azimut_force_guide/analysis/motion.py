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
How the robot moved: limit cycles, and whether it stopped when the hands let go.

The same measures serve the control-quality benchmark (bench/control_quality.py, on the
simulator's ground truth) and a trial's summary (the demo's bag, a robot's bag or log): a
limit cycle is the amplitude of the speed's 1-6 Hz band while pushed (the admittance loop
closed through the robot's inertia oscillates at 3-4 Hz); after a let-go, the time until the
speed stays below 0.01 m/s and the largest speed after the first second (the drift).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from azimut_force_guide.analysis.trial_data import Series, TrialData
import numpy as np
from scipy import signal

__all__ = [
    'HANDS_OFF_N',
    'MotionQuality',
    'band_amplitude',
    'motion_quality',
    'rise_time_s',
    'stop_time_s',
]

BAND_HZ = (1.0, 6.0)
STOPPED_M_S = 0.01
# A push below this (handle sensor, else the estimate) is no hand on the handle.
HANDS_OFF_N = 0.5
# Hands off for less than this is a regrip, not a let-go.
_LET_GO_S = 1.5
_GRID_HZ = 100.0
# A limit cycle is judged this far from the hands taking or leaving the handle.
_SETTLE_S = 1.0


def band_amplitude(values: np.ndarray, rate_hz: float, low_hz: float, high_hz: float) -> float:
    """Give sqrt(2) x RMS of a signal's low_hz-high_hz band (a sine's amplitude in the band)."""
    if len(values) < 3 * rate_hz / low_hz:
        return 0.0
    sos = signal.butter(2, [low_hz, high_hz], btype='bandpass', fs=rate_hz, output='sos')
    band = signal.sosfiltfilt(sos, values - np.mean(values))
    return float(math.sqrt(2.0) * np.sqrt(np.mean(band**2)))


def rise_time_s(t_s: np.ndarray, values: np.ndarray, step_s: float, settle_s: float) -> float:
    """
    Measure the time from step_s to the first 10 % of a step response (nan if none).

    10 % of the way from the mean over the 0.2 s before step_s to the value at
    step_s + settle_s.
    """
    before = values[(t_s >= step_s - 0.2) & (t_s < step_s)]
    after_index = int(np.searchsorted(t_s, step_s + settle_s))
    if not len(before) or after_index >= len(t_s):
        return math.nan
    start, end = float(np.mean(before)), float(values[after_index])
    change = end - start
    if change == 0.0:
        return math.nan
    window = (t_s >= step_s) & (t_s <= step_s + settle_s)
    moved = (values[window] - start) / change >= 0.1
    if not np.any(moved):
        return math.nan
    return float(t_s[window][int(np.argmax(moved))] - step_s)


def stop_time_s(t_s: np.ndarray, speed: np.ndarray, release_s: float, threshold: float) -> float:
    """
    Measure the time from release_s until |speed| is below threshold for good.

    0 if it never was above after release_s; inf if it still is at the end.
    """
    after = t_s >= release_s
    above = np.abs(speed[after]) >= threshold
    if not np.any(above):
        return 0.0
    if above[-1]:
        return math.inf
    last = int(np.nonzero(above)[0][-1])
    return float(t_s[after][last + 1] - release_s)


@dataclass(frozen=True)
class MotionQuality:
    """
    How the robot moved in a trial.

    Attributes:
        limit_cycle_m_s: Amplitude of the speed's 1-6 Hz band while pushed (1 s or more from
            the hands taking or leaving the handle).
        let_goes: Times the hands left the handle for 1.5 s or more.
        stop_time_s: The longest time from a let-go until the speed stayed below 0.01 m/s
            (inf: it never did before the hands came back or the trial ended).
        drift_m_s: The largest speed from 1 s after a let-go until the hands came back.

    """

    limit_cycle_m_s: float | None
    let_goes: int
    stop_time_s: float | None
    drift_m_s: float | None

    def line(self) -> str:
        """Say it in one line."""
        cycle = 'n/a' if self.limit_cycle_m_s is None else f'{self.limit_cycle_m_s * 1e3:.1f} mm/s'
        text = f'limit cycle (1-6 Hz band of the speed, pushed): {cycle}; '
        if not self.let_goes:
            return text + 'the hands never let go'
        return (
            f'{text}after letting go ({self.let_goes}x): stopped within '
            f'{self.stop_time_s:.2f} s, drift {self.drift_m_s * 1e3:.1f} mm/s'
        )


def _speed_on_grid(path: Series) -> tuple[np.ndarray, np.ndarray]:
    grid = np.arange(path.t_s[0], path.t_s[-1], 1.0 / _GRID_HZ)
    x = np.interp(grid, path.t_s, path.values[:, 0])
    y = np.interp(grid, path.t_s, path.values[:, 1])
    return grid, np.hypot(np.gradient(x, grid), np.gradient(y, grid))


def _hands_off_spans(grid: np.ndarray, hands_on: np.ndarray) -> list[tuple[float, float]]:
    spans, start = [], None
    for t, on in zip(grid, hands_on, strict=True):
        if not on and start is None:
            start = t
        elif on and start is not None:
            spans.append((start, t))
            start = None
    if start is not None:
        spans.append((start, grid[-1]))
    return [(a, b) for a, b in spans if b - a >= _LET_GO_S]


def _limit_cycle(grid: np.ndarray, speed: np.ndarray, hands_on: np.ndarray) -> float | None:
    # The band of the whole continuous speed (cutting out pieces first would put their joins
    # in the band), judged where the robot is pushed and moving and at least a second away
    # from the hands taking or leaving the handle: a start from rest or a stop is a transient,
    # not a cycle (and the zero-phase filter spreads it a little both ways).
    if len(speed) < 3 * _GRID_HZ / BAND_HZ[0]:
        return None
    sos = signal.butter(2, BAND_HZ, btype='bandpass', fs=_GRID_HZ, output='sos')
    band = signal.sosfiltfilt(sos, speed - np.mean(speed))
    changes = grid[1:][hands_on[1:] != hands_on[:-1]]
    settled = np.ones(len(grid), dtype=bool)
    for change in np.concatenate([[grid[0]], changes]):
        settled &= np.abs(grid - change) >= _SETTLE_S
    judged = hands_on & (speed > STOPPED_M_S) & settled
    if not judged.any():
        return None
    return float(math.sqrt(2.0) * np.sqrt(np.mean(band[judged] ** 2)))


def motion_quality(data: TrialData) -> MotionQuality | None:
    """
    Measure the limit cycle and the let-gos of a trial (None without a path or a push).

    The path is the best one known (ground truth, else odometry); the push is the handle
    sensor's, else the estimate's.
    """
    path, push = data.path, data.push
    if len(path) < 2 or len(push) < 2:
        return None
    grid, speed = _speed_on_grid(path)
    if len(grid) < 2:
        return None
    hands_on = np.interp(grid, push.t_s, push.values[:, 0]) >= HANDS_OFF_N
    cycle = _limit_cycle(grid, speed, hands_on)
    spans = _hands_off_spans(grid, hands_on)
    stops, drifts = [], []
    for start, end in spans:
        inside = (grid >= start) & (grid <= end)
        stops.append(stop_time_s(grid[inside], speed[inside], start, STOPPED_M_S))
        late = inside & (grid >= start + 1.0)
        drifts.append(float(speed[late].max()) if late.any() else 0.0)
    return MotionQuality(
        limit_cycle_m_s=cycle,
        let_goes=len(spans),
        stop_time_s=max(stops) if stops else None,
        drift_m_s=max(drifts) if drifts else None,
    )
