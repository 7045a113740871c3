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

"""The force guide's diagnostics, free of ROS: its state, what holds it, rate, loss, cost."""

from __future__ import annotations

from azimut_force_guide.core.tare import TorqueTare
from azimut_force_guide.diagnostics import ERROR, key_values, OK, Status, WARN
from azimut_force_guide.guide.controller import ForceGuide
from azimut_force_guide.guide.supervisor import GuideState

__all__ = ['ProcessingStats', 'guide_status']

_LEVELS = {GuideState.ENABLED: OK, GuideState.DISABLED: WARN, GuideState.FAULT: ERROR}


class ProcessingStats:
    """Processing time per sample between two reports, and the samples taken in all."""

    def __init__(self) -> None:
        self._total_s = 0.0
        self._max_s = 0.0
        self._count = 0
        self.samples = 0

    def sample(self, processing_s: float) -> None:
        """Take one sample's processing time, s."""
        self._total_s += processing_s
        self._max_s = max(self._max_s, processing_s)
        self._count += 1
        self.samples += 1

    def report(self) -> tuple[float, float, int]:
        """Give (mean us, max us, samples in all) and start the next report's period."""
        mean = self._total_s / self._count if self._count else 0.0
        report = (mean * 1e6, self._max_s * 1e6, self.samples)
        self._total_s, self._max_s, self._count = 0.0, 0.0, 0
        return report


def _tare_state(tare: TorqueTare) -> str:
    if not tare.samples:
        return 'off'
    return 'measuring' if tare.collecting else 'done'


def guide_status(node: str, guide: ForceGuide, stats: ProcessingStats, now_s: float) -> Status:
    """
    Describe the force guide for /diagnostics.

    Args:
        node: The node's name.
        guide: The guide.
        stats: Its processing times (the report restarts them).
        now_s: Steady time (what holds the guide now: stale input).

    """
    supervisor = guide.supervisor
    state = guide.state
    rate = supervisor.measured_rate_hz
    mean_us, max_us, samples = stats.report()
    holding = supervisor.holding(now_s)
    message = state.value
    if state is GuideState.FAULT:
        message += f': {supervisor.fault_reason}'
    if holding and state is not GuideState.ENABLED:
        message += f'; enable refused while: {holding}'
    tare = guide.pipeline.tare
    if tare.collecting and tare.refusals:
        message += f'; tare refused {tare.refusals} times: a hand on the handle?'
    items = {
        'state': state.value,
        'fault_reason': supervisor.fault_reason,
        'holding': holding or 'nothing',
        'faults': supervisor.fault_count,
        'rate_hz': f'{supervisor.limits.rate_hz:g}',
        'measured_rate_hz': f'{rate:.2f}' if rate is not None else 'n/a',
        'samples': samples,
        'samples_lost': supervisor.samples_lost,
        'saturated_samples': guide.saturated_count,
        'mode1_clamped_samples': guide.clamped_count,
        'tare': _tare_state(tare),
        'tare_refusals': tare.refusals,
        'processing_mean_us': f'{mean_us:.0f}',
        'processing_max_us': f'{max_us:.0f}',
    }
    return Status(_LEVELS[state], f'{node}: force guide', message, values=key_values(items))
