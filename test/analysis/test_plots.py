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

"""The four figures are written as PNG files, with or without ground truth."""

import dataclasses

from azimut_force_guide.analysis.plots import PLOT_FILES, write_plots
from azimut_force_guide.analysis.trial_data import Series, TrialData
from azimut_force_guide.errors import AzimutError
import numpy as np
import pytest

PNG = b'\x89PNG\r\n\x1a\n'


def trial() -> TrialData:
    t = np.linspace(0.0, 5.0, 501)
    wrench = np.column_stack([5.0 * np.sin(t), np.zeros_like(t), np.cos(t)])
    pose = np.column_stack([np.zeros_like(t), 0.2 * t, np.full_like(t, np.pi / 2)])
    return TrialData(
        estimated_wrench=Series(t, wrench),
        measured_wrench=Series(t, wrench * 1.1),
        command_twist=Series(t, np.column_stack([0.2 + 0 * t, 0.1 * np.cos(t)])),
        odom_pose=Series(t, np.column_stack([0.2 * t, 0 * t, 0 * t])),
        odom_twist=Series(t, np.column_stack([0.2 + 0 * t, 0 * t])),
        true_pose=Series(t, pose),
        course=np.array([[0.0, 0.0], [0.0, 1.0]]),
        obstacle=(0.3, 0.5, 0.1),
    )


@pytest.mark.parametrize('ground_truth', [True, False])
def test_four_png_files(tmp_path, ground_truth):
    data = trial()
    if not ground_truth:  # a robot trial: no simulator, no handle sensor, no course
        data = dataclasses.replace(
            data,
            measured_wrench=Series.empty(3),
            true_pose=Series.empty(3),
            course=None,
            obstacle=None,
        )
    written = write_plots(data, tmp_path / 'plots')
    assert sorted(p.name for p in written) == sorted(PLOT_FILES.values())
    for path in written:
        content = path.read_bytes()
        assert content.startswith(PNG) and len(content) > 10_000


def test_unwritable_folder_is_a_clear_error(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('not a folder')
    with pytest.raises(AzimutError, match='cannot write plots'):
        write_plots(trial(), blocker / 'plots')
