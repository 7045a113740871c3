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

"""The plots of a trial, after the paper's figures 8 to 13 (PNG, matplotlib without a display)."""

from __future__ import annotations

import os
from pathlib import Path

from azimut_force_guide.analysis.trial_data import Series, TrialData
from azimut_force_guide.errors import AzimutError
import numpy as np

__all__ = ['PLOT_FILES', 'write_plots']

PLOT_FILES = {
    'wrench': 'fig08-09_force_torque.png',
    'response': 'fig10-11_velocity_vs_push.png',
    'path': 'fig12_path.png',
    'velocity': 'fig13_velocity.png',
}


def _pyplot():
    import matplotlib

    matplotlib.use('Agg')  # files only: no display on a robot PC or in CI
    import matplotlib.pyplot as plt

    return plt


def _plot(axis, series: Series, column: int, style: str, label: str) -> None:
    if len(series):
        axis.plot(series.t_s, series.values[:, column], style, linewidth=1.0, label=label)


def _two_panels(plt, title: str, solid, dashed, rows):
    """
    Two stacked time plots of two sources, solid and dashed.

    solid, dashed: (series, label); rows: (y label, column) for the top and the bottom plot.
    """
    figure, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for axis, (ylabel, column) in zip(axes, rows, strict=True):
        _plot(axis, solid[0], column, '-', solid[1])
        _plot(axis, dashed[0], column, '--', dashed[1])
        axis.set_ylabel(ylabel)
        axis.grid(True, alpha=0.3)
        axis.legend(loc='upper right', fontsize=8)
    axes[0].set_title(title)
    axes[1].set_xlabel('time (s)')
    return figure


def _wrench_figure(plt, data: TrialData):
    return _two_panels(
        plt,
        'Fig. 8-9: computed vs measured force and torque',
        (data.estimated_wrench, 'computed from the DEA torques'),
        (data.measured_wrench, 'measured at the handle'),
        [('translational force F_x (N)', 0), ('rotational torque T_z (N m)', 2)],
    )


def _response_figure(plt, data: TrialData):
    figure, (linear, angular) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    push = data.estimated_wrench
    for axis, column, wrench_column, unit, name in (
        (linear, 0, 0, 'm/s', 'translational velocity'),
        (angular, 1, 2, 'rad/s', 'rotational velocity'),
    ):
        _plot(axis, data.command_twist, column, '-', f'commanded {name}')
        if len(data.replayed_twist):
            _plot(axis, data.replayed_twist, column, ':', 'the pipeline on the same samples')
        axis.set_ylabel(f'{name} ({unit})')
        axis.grid(True, alpha=0.3)
        right = axis.twinx()
        _plot(right, push, wrench_column, '--', 'applied (computed)')
        right.set_ylabel('force (N)' if column == 0 else 'torque (N m)')
        right.tick_params(colors='tab:orange')
        for line in right.get_lines():
            line.set_color('tab:orange')
        axis.legend(loc='upper left', fontsize=8)
    linear.set_title('Fig. 10-11: velocity command (solid) vs applied effort (dash, right axis)')
    angular.set_xlabel('time (s)')
    return figure


def _path_figure(plt, data: TrialData):
    figure, axis = plt.subplots(figsize=(6, 7))
    if data.course is not None:
        axis.plot(data.course[:, 0], data.course[:, 1], 'k--', linewidth=1.0, label='course')
        axis.plot(*data.course[-1], 'k*', markersize=12, label='goal')
    if data.obstacle is not None:
        x, y, radius = data.obstacle
        axis.add_patch(plt.Circle((x, y), radius, color='0.7', label='obstacle'))
    if len(data.true_pose):
        xy = data.true_pose.values
        axis.plot(xy[:, 0], xy[:, 1], '-', linewidth=1.5, label='driven path (ground truth)')
    if len(data.odom_pose):
        odom = data.odom_pose.values
        if len(data.true_pose):
            # Odometry starts at its own origin: put it where the robot started.
            odom = _in_world(odom, data.true_pose.values[0])
        axis.plot(odom[:, 0], odom[:, 1], ':', linewidth=1.2, label='wheel odometry')
    path = data.path
    if len(path):
        every = max(len(path) // 20, 1)
        pose = path.values[::every]
        if path is data.odom_pose and len(data.true_pose):
            pose = _in_world(pose, data.true_pose.values[0])
        axis.quiver(
            pose[:, 0],
            pose[:, 1],
            np.cos(pose[:, 2]),
            np.sin(pose[:, 2]),
            angles='xy',
            scale=12,
            width=0.004,
            label='heading',
        )
    axis.set_aspect('equal', adjustable='datalim')
    axis.set_xlabel('x (m)')
    axis.set_ylabel('y (m)')
    axis.set_title('Fig. 12: course and driven path')
    axis.grid(True, alpha=0.3)
    axis.legend(loc='best', fontsize=8)
    return figure


def _in_world(odom: np.ndarray, start: np.ndarray) -> np.ndarray:
    c, s = np.cos(start[2]), np.sin(start[2])
    x = start[0] + c * odom[:, 0] - s * odom[:, 1]
    y = start[1] + s * odom[:, 0] + c * odom[:, 1]
    return np.column_stack([x, y, odom[:, 2] + start[2]])


def _velocity_figure(plt, data: TrialData):
    return _two_panels(
        plt,
        'Fig. 13: translational and rotational velocity',
        (data.odom_twist, 'measured (wheel odometry)'),
        (data.command_twist, 'commanded'),
        [('translational velocity (m/s)', 0), ('rotational velocity (rad/s)', 1)],
    )


def write_plots(data: TrialData, folder: str | os.PathLike) -> list[Path]:
    """
    Write the four PNG figures into folder (created if needed); return their paths.

    Raises:
        AzimutError: The folder or a file cannot be written.

    """
    plt = _pyplot()
    folder = Path(folder)
    written = []
    makers = {
        'wrench': _wrench_figure,
        'response': _response_figure,
        'path': _path_figure,
        'velocity': _velocity_figure,
    }
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for key, make in makers.items():
            figure = make(plt, data)
            try:
                figure.tight_layout()
                target = folder / PLOT_FILES[key]
                figure.savefig(target, dpi=110)
                written.append(target)
            finally:
                plt.close(figure)
    except OSError as error:
        raise AzimutError(f'{folder}: cannot write plots: {error}') from error
    return written
