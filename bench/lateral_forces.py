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
How much of the estimate's error the tyres' lateral forces explain (issue 12, stretch).

A force along a wheel's axle passes through its steering axis: the DEAs never see the tyres'
lateral forces, which in a Mode-1 turn carry the centripetal force and most of the yaw moment.
This runs the robot configuration on the S bend and the paper's course for every plant variant
of bench/control_quality.py and compares the torque and force RMS errors (against the handle's
ground truth, hands on) with what they become when the simulator's true lateral wrench, delayed
by the DEA's lag and filtered like the torques, is taken out: the gain a perfect lateral-force
observer would bring, an upper bound for any real one. Writes bench/results/lateral_forces.json.
About 5 min on one core.
"""

from __future__ import annotations

import math
import sys

from azimut_force_guide.closed_loop import run_closed_loop
from azimut_force_guide.sim.user import load_course, UserParams
from bench.common import table, write_result
from bench.control_quality import (
    COURSES,
    CRUISE_M_S,
    ROBOT,
    USER_START_S,
    Variant,
    VARIANTS,
)
import numpy as np
from scipy import signal

COURSE_NAMES = ('s_bend', 'paper_fig12')


def as_the_deas_see_it(values: np.ndarray, lag_s: float) -> np.ndarray:
    """Build the DEA's first-order lag, then the robot configuration's torque filter."""
    if lag_s > 0.0:
        pole = math.exp(-0.01 / lag_s)
        values = signal.lfilter([1.0 - pole], [1.0, -pole], values, axis=0)
    sos = signal.butter(ROBOT.filter_order, ROBOT.filter_cutoff_hz, fs=ROBOT.rate_hz, output='sos')
    return signal.sosfilt(sos, values, axis=0)


def trial(variant: Variant, course_name: str) -> dict:
    """Errors with and without the true lateral wrench, on one course."""
    log, _, _ = run_closed_loop(
        load_course(COURSES / f'{course_name}.yaml'),
        params=ROBOT,
        max_time_s=120.0,
        user=UserParams(cruise_speed_m_s=CRUISE_M_S),
        physics=variant.physics(),
        user_start_s=USER_START_S,
    )
    data = log.arrays()
    hands = data['hands_on'] & (data['t_s'] >= USER_START_S)
    lateral = as_the_deas_see_it(data['lateral'], variant.dea_lag_ms / 1000.0)
    truth, estimate = data['applied'], data['estimated']

    def rms(values):
        return float(np.sqrt(np.mean(values[hands] ** 2)))

    return {
        'torque_rms_nm': rms(estimate[:, 2] - truth[:, 2]),
        'torque_rms_without_lateral_nm': rms(estimate[:, 2] - lateral[:, 1] - truth[:, 2]),
        'force_rms_n': rms(estimate[:, 0] - truth[:, 0]),
        'force_rms_without_lateral_n': rms(estimate[:, 0] - lateral[:, 0] - truth[:, 0]),
        'mean_twist_nm': float(np.mean(np.abs(truth[hands, 2]))),
    }


def share(error: float, twist: float) -> str:
    """Give an error and its share of the mean twist."""
    return f'{error:.2f} ({100 * error / twist:.0f} %)'


def main() -> int:
    """Run every variant on both courses, print the table, write the JSON."""
    rows, result = [], {}
    for variant in VARIANTS:
        for name in COURSE_NAMES:
            r = trial(variant, name)
            result[f'{variant.name} {name}'] = r
            rows.append(
                [
                    variant.name,
                    name,
                    share(r['torque_rms_nm'], r['mean_twist_nm']),
                    share(r['torque_rms_without_lateral_nm'], r['mean_twist_nm']),
                    f'{r["force_rms_n"]:.2f}',
                    f'{r["force_rms_without_lateral_n"]:.2f}',
                ]
            )
            print(f'{variant.name} {name}', file=sys.stderr, flush=True)
    print(
        table(
            rows,
            [
                'plant',
                'course',
                'torque RMS N m (% of twist)',
                'with a perfect lateral observer',
                'force RMS N',
                'with a perfect lateral observer',
            ],
        )
    )
    write_result('lateral_forces', {'trials': result})
    return 0


if __name__ == '__main__':
    sys.exit(main())
