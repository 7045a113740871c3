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
Cost per sample of the core pipeline, against a naive implementation, and the node's CPU.

The naive one is what a first version would do: each wheel filtered by its own scipy
``sosfilt`` call with its own state, arrays rebuilt from lists every cycle, the wrench summed in
a Python loop. Both run side by side on the same samples (the example trial, cycled) and must
give the same commands (to 1e-12, checked) before their times are compared.

The same again with the stages of the control work (the robot configuration,
config/azimut3.yaml: Butterworth filter, torque tare, inertia compensation from the wheel
odometry, hands-off detection), fed the trial's wheel speeds and steer rates too. Its naive
version is the same pipeline with each of its channels (four torques and four accelerations)
filtered by its own scipy ``sosfilt`` call, as the first version filtered.

Then the force_guide node as its own process, fed joint_states at 100 Hz for --node-seconds:
its CPU share (user + system time / wall time, from /proc).

Writes bench/results/core_cost.json.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from azimut_force_guide.core.admittance import (
    admittance_step,
    AdmittanceCoefficients,
)
from azimut_force_guide.core.icr import twist_to_icr
from azimut_force_guide.core.lowpass import design_chebyshev_sos
from azimut_force_guide.core.mode1 import clamp_to_mode1
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.core.pipeline import ForceGuidePipeline
from azimut_force_guide.core.velocity_ratio import max_rate, velocity_ratio
from bench.common import (
    core_rows,
    cpu_seconds,
    JointStateFeeder,
    percentiles_us,
    start_force_guide,
    table,
    write_result,
)
import numpy as np
from scipy import signal


class NaivePipeline:
    """The same stages, written the naive way (per-wheel scipy calls, lists, Python loops)."""

    def __init__(self, params: PipelineParams) -> None:
        self.params = params
        self.sos = design_chebyshev_sos(
            params.filter_order, params.filter_ripple_db, params.filter_cutoff_hz, params.rate_hz
        )
        self.coefficients = AdmittanceCoefficients.from_physical(
            params.translational_mass_kg,
            params.translational_damping_n_s_per_m,
            params.rotational_inertia_kg_m2,
            params.rotational_damping_n_m_s_per_rad,
            params.dt_s,
        )
        self.zi = [np.zeros((self.sos.shape[0], 2)) for _ in range(4)]
        self.v, self.w, self.x, self.z = 0.0, 0.0, 1.0, 0.0

    def step(self, torque_nm, steer_angle_rad) -> float:
        """One sample; returns the velocity ratio."""
        p, g = self.params, self.params.geometry
        filtered = []
        for i in range(4):
            tau = float(torque_nm[i])
            band = p.torque_deadband_nm
            dz = 0.0 if abs(tau) <= band else tau - math.copysign(band, tau)
            y, self.zi[i] = signal.sosfilt(self.sos, np.array([dz]), zi=self.zi[i])
            filtered.append(float(y[0]))
        fx = fy = tz = 0.0
        for i in range(4):
            f = -filtered[i] / float(g.d[i])
            b = float(steer_angle_rad[i])
            fx += f * math.cos(b)
            fy += f * math.sin(b)
            tz += filtered[i] + f * (float(g.x[i]) * math.sin(b) - float(g.y[i]) * math.cos(b))
        v, w = admittance_step(self.v, self.w, fx, tz, self.coefficients)
        w, _ = clamp_to_mode1(v, w, p.min_icr_distance_m)
        icr = twist_to_icr(v, w, self.x, self.z)
        ratio, scale = velocity_ratio(
            icr.rate, max_rate(icr.icr_x, icr.icr_z, p.max_wheel_speed_m_s, g)
        )
        self.v, self.w = v * scale, w * scale
        self.x, self.z = icr.icr_x, icr.icr_z
        return ratio


class _PerChannelSosfilt:
    """A filter bank the first way: one scipy ``sosfilt`` call and state per channel."""

    def __init__(self, sos: np.ndarray, channels: int) -> None:
        self.sos = np.array(sos, dtype=float)
        self.zi = [np.zeros((self.sos.shape[0], 2)) for _ in range(channels)]

    def reset(self) -> None:
        for zi in self.zi:
            zi[...] = 0.0

    def step(self, sample: np.ndarray) -> np.ndarray:
        out = []
        for channel, value in enumerate(list(sample)):
            y, self.zi[channel] = signal.sosfilt(self.sos, np.array([value]), zi=self.zi[channel])
            out.append(float(y[0]))
        return np.array(out)

    def step_values(self, values: list[float]) -> list[float]:
        """Filter one sample given as a list (the pipeline's entry), through :meth:`step`."""
        return self.step(np.array(values)).tolist()


class NaiveRobotPipeline(ForceGuidePipeline):
    """The robot configuration's pipeline with each channel filtered by its own scipy call."""

    @staticmethod
    def _filter_bank(params: PipelineParams):
        return _PerChannelSosfilt(
            ForceGuidePipeline._design(params), ForceGuidePipeline._channels(params)
        )


def inputs() -> dict[str, np.ndarray]:
    """Torques, steer angles and rates, wheel speeds of every sample of the example trial."""
    from azimut_force_guide.replay import replay_log
    from azimut_force_guide.resources import package_data_file

    rows = list(replay_log(package_data_file('example_push.log'), PipelineParams()))
    speeds = [
        [w.wheel_speed_m_s for w in r.sample.wheels.wheels] if r.sample.wheels else [0.0] * 4
        for r in rows
    ]
    return {
        'torque_nm': np.array([r.sample.torque_nm for r in rows]),
        'steer_angle_rad': np.array([r.sample.steer_angle_rad for r in rows]),
        'steer_rate_rad_s': np.array([r.sample.steer_rate_rad_s for r in rows]),
        'wheel_speed_m_s': np.array(speeds),
    }


def _robot_params() -> PipelineParams:
    from azimut_force_guide.replay import load_pipeline_params
    from azimut_force_guide.resources import config_file

    return load_pipeline_params(config_file('azimut3.yaml'))


def time_pipelines(steps: int, robot: bool = False) -> dict:
    """
    Per-step times of both, interleaved sample by sample (same machine state for both).

    Args:
        steps: Samples to time (the trial cycled).
        robot: The robot configuration (the control work's stages) instead of the paper's.

    """
    data = inputs()
    if robot:
        params = _robot_params()
        fast, naive = ForceGuidePipeline(params), NaiveRobotPipeline(params)
        fast.start_tare()
        naive.start_tare()
    else:
        params = PipelineParams()
        fast, naive = ForceGuidePipeline(params), NaivePipeline(params)
    t_fast, t_naive, worst = [], [], 0.0
    clock = time.perf_counter
    count = len(data['torque_nm'])
    for n in range(steps):
        tau, beta = data['torque_nm'][n % count], data['steer_angle_rad'][n % count]
        if robot:
            extra = (data['wheel_speed_m_s'][n % count], data['steer_rate_rad_s'][n % count])
            start = clock()
            ratio = fast.step(tau, beta, *extra).velocity_ratio
            middle = clock()
            ratio_naive = naive.step(tau, beta, *extra).velocity_ratio
            end = clock()
        else:
            start = clock()
            ratio = fast.step(tau, beta).velocity_ratio
            middle = clock()
            ratio_naive = naive.step(tau, beta)
            end = clock()
        t_fast.append(middle - start)
        t_naive.append(end - middle)
        worst = max(worst, abs(ratio - ratio_naive))
    if worst > 1e-12:
        raise SystemExit(f'the two pipelines disagree by {worst}')
    fast_us, naive_us = percentiles_us(t_fast), percentiles_us(t_naive)
    return {
        'pipeline': fast_us,
        'naive': naive_us,
        'max_command_difference': worst,
        'speedup_mean': naive_us['mean_us'] / fast_us['mean_us'],
    }


def node_cpu(seconds: float) -> dict:
    """Measure the force_guide node's CPU share at 100 Hz, fed by this process over DDS."""
    import rclpy

    child = start_force_guide()
    rclpy.init()
    node = rclpy.create_node('bench_feeder')
    data = inputs()
    feeder = JointStateFeeder(node, data['torque_nm'], data['steer_angle_rad'])
    feeder.wait_for_subscriber()
    cpu_before, wall_before = cpu_seconds(child.pid), time.monotonic()
    count = feeder.run(100.0, int(seconds * 100))
    cpu_s, wall_s = cpu_seconds(child.pid) - cpu_before, time.monotonic() - wall_before
    child.terminate()
    child.wait(30)
    node.destroy_node()
    rclpy.shutdown()
    return {
        'rate_hz': 100.0,
        'samples': count,
        'cpu_s': cpu_s,
        'wall_s': wall_s,
        'cpu_share': cpu_s / wall_s,
    }


def main() -> int:
    """Run both measurements, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--steps', type=int, default=20_000)
    parser.add_argument('--node-seconds', type=float, default=30.0)
    args = parser.parse_args()
    result = time_pipelines(args.steps)
    result['robot'] = time_pipelines(args.steps, robot=True)
    result['node'] = node_cpu(args.node_seconds)
    print(table(core_rows(result), ['implementation', 'steps', 'mean us', 'p99 us']))
    print(f'speed-up (mean): {result["speedup_mean"]:.2f}x, with the control work\'s stages: '
          f'{result["robot"]["speedup_mean"]:.2f}x')
    print(f'force_guide node at 100 Hz: {100 * result["node"]["cpu_share"]:.1f} % of one core')
    path = write_result('core_cost', result)
    print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
