#!/usr/bin/env python3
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
Linear analysis of the loop the DEAs close through the robot's own inertia (issue 12).

The DEAs sense the ground's forces, i.e. ``F_user - M a``; the admittance turns that into the
speed command, the wheel modules' velocity loops into motion, and the motion comes back as
``-M a``. With the inertia compensation ``+ M_c a`` (odometry acceleration, lagged by
compensation_lag_s and filtered like the torques) the loop gain, cut at the speed command, is

    L(jw) = A(jw) e^{-jw T (1.5 + N)} H_f(e^{jwT}) jw [M H_dea(jw) - M_c H_c(jw)] W(jw)

with A = 1 / (M_v s + D) the admittance, T the sample period, N samples of command latency
(plus one of computation and half of the zero-order hold), H_f the torque filter, H_dea the
DEA's first-order elastic lag, H_c the compensation's lag (plus the odometry's one-sample
delay), W the chassis speed's response to the command through four PI wheel loops,
``W = 4 (K_p s + K_i) / (M s^2 + 4 K_p s + 4 K_i)``. The loop is open-loop stable, so it is
unstable when |L| > 1 where its phase crosses -180 deg: the gain margin is the smallest
1 / |L| there, and the crossing frequency is that of the oscillation.

Prints, for the paper's pipeline and the robot configuration, the gain margin on every plant
variant of bench/control_quality.py, and the virtual mass each would need; then checks the
prediction against the simulator (the paper's pipeline on the nominal plant: the predicted
frequency against the spectral peak of the simulated force estimate). Writes
bench/results/loop_analysis.json. Seconds to run.
"""

from __future__ import annotations

import math
import sys

from azimut_force_guide.closed_loop import run_closed_loop
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.sim.user import load_course
from bench.common import table, write_result
from bench.control_quality import (
    COURSES,
    LOADS,
    PAPER,
    ROBOT,
    Variant,
    VARIANTS,
    WHEEL_LOOPS,
)
import numpy as np
from scipy import signal

FREQUENCIES_RAD_S = np.logspace(-1, math.log10(math.pi / 0.01 * 0.99), 3000)


def filter_sos(params: PipelineParams) -> np.ndarray:
    """Design the torque filter's sections, as the pipeline designs them."""
    if params.filter_type == 'chebyshev':
        return signal.cheby1(
            params.filter_order,
            params.filter_ripple_db,
            params.filter_cutoff_hz,
            fs=params.rate_hz,
            output='sos',
        )
    return signal.butter(
        params.filter_order, params.filter_cutoff_hz, fs=params.rate_hz, output='sos'
    )


def loop_gain(params: PipelineParams, variant: Variant, virtual_mass_kg: float | None = None):
    """L(jw) on FREQUENCIES_RAD_S for a configuration on a plant variant."""
    w = FREQUENCIES_RAD_S
    s = 1j * w
    dt = params.dt_s
    mass, _ = LOADS[variant.load]
    gain, integral = WHEEL_LOOPS[variant.wheels]
    _, h_filter = signal.sosfreqz(filter_sos(params), worN=w * dt)
    m_v = virtual_mass_kg if virtual_mass_kg is not None else params.translational_mass_kg
    admittance = 1.0 / (m_v * s + params.translational_damping_n_s_per_m)
    wheels = 4 * (gain * s + integral) / (mass * s * s + 4 * gain * s + 4 * integral)
    h_dea = 1.0 / (variant.dea_lag_ms / 1000.0 * s + 1.0)
    compensation = params.compensation_mass_min_kg if params.compensates_inertia else 0.0
    h_comp = np.exp(-s * dt) / (params.compensation_lag_s * s + 1.0)
    delay = np.exp(-s * dt * (1.5 + variant.latency_samples))
    return admittance * delay * h_filter * s * (mass * h_dea - compensation * h_comp) * wheels


def gain_margin(loop: np.ndarray) -> tuple[float, float]:
    """(smallest 1 / |L| at a -180 deg crossing, its frequency in Hz)."""
    phase = np.unwrap(np.angle(loop))
    margin, frequency = math.inf, math.nan
    for n in range(-8, 8):
        crossing = -math.pi + 2 * math.pi * n
        for k in np.nonzero((phase[:-1] - crossing) * (phase[1:] - crossing) < 0)[0]:
            if 1.0 / abs(loop[k + 1]) < margin:
                margin = 1.0 / abs(loop[k + 1])
                frequency = FREQUENCIES_RAD_S[k + 1] / (2 * math.pi)
    return margin, frequency


def needed_virtual_mass(params: PipelineParams, variant: Variant) -> float:
    """Smallest virtual mass with a gain margin of at least 1.5 (bisection, kg)."""
    low, high = 1.0, 400.0
    if gain_margin(loop_gain(params, variant, high))[0] < 1.5:
        return math.inf
    for _ in range(30):
        middle = 0.5 * (low + high)
        if gain_margin(loop_gain(params, variant, middle))[0] >= 1.5:
            high = middle
        else:
            low = middle
    return high


def simulated_frequency_hz() -> float:
    """Spectral peak (1-10 Hz) of the paper pipeline's force estimate on the nominal plant."""
    course = load_course(COURSES / 'straight_4m.yaml')
    log, _, _ = run_closed_loop(course, params=PAPER, max_time_s=20.0, user_start_s=0.5)
    estimate = log.arrays()['estimated'][300:, 0]
    frequencies, power = signal.welch(estimate - estimate.mean(), fs=100.0, nperseg=512)
    band = (frequencies > 1.0) & (frequencies < 10.0)
    return float(frequencies[band][np.argmax(power[band])])


def main() -> int:
    """Print the margins, check one prediction against the simulator, write the JSON."""
    rows, result = [], {}
    for variant in VARIANTS:
        entry = {}
        for name, params in (('paper', PAPER), ('robot', ROBOT)):
            margin, frequency = gain_margin(loop_gain(params, variant))
            entry[name] = {
                'gain_margin': margin,
                'crossing_hz': frequency,
                'virtual_mass_needed_kg': needed_virtual_mass(params, variant),
            }
        result[variant.name] = entry
        rows.append(
            [
                variant.name,
                f'{entry["paper"]["gain_margin"]:.2f} at {entry["paper"]["crossing_hz"]:.1f} Hz',
                f'{entry["paper"]["virtual_mass_needed_kg"]:.0f}',
                f'{entry["robot"]["gain_margin"]:.2f} at {entry["robot"]["crossing_hz"]:.1f} Hz',
                f'{entry["robot"]["virtual_mass_needed_kg"]:.0f}',
            ]
        )
    predicted = result[VARIANTS[0].name]['paper']['crossing_hz']
    simulated = simulated_frequency_hz()
    print(
        table(
            rows,
            [
                'plant (wheels/load/DEA lag ms/latency)',
                'paper: gain margin',
                'paper: M_v for margin 1.5, kg',
                'robot: gain margin',
                'robot: M_v for margin 1.5, kg',
            ],
        )
    )
    print(
        f'\npaper pipeline, nominal plant: predicted oscillation {predicted:.2f} Hz, '
        f'simulated {simulated:.2f} Hz'
    )
    write_result(
        'loop_analysis',
        {'variants': result, 'check': {'predicted_hz': predicted, 'simulated_hz': simulated}},
    )
    return 0


if __name__ == '__main__':
    sys.exit(main())
