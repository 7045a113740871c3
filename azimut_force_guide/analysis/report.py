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

"""A trial's report folder: the plots, summary.txt and metrics.json (the demo and analyze)."""

from __future__ import annotations

import json
import os
from pathlib import Path

from azimut_force_guide.analysis.metrics import measure, TrialMetrics
from azimut_force_guide.analysis.plots import write_plots
from azimut_force_guide.analysis.trial_data import TrialData
from azimut_force_guide.errors import AzimutError

__all__ = ['write_report']


def write_report(data: TrialData, folder: str | os.PathLike) -> tuple[TrialMetrics, list[Path]]:
    """
    Measure the trial, write its plots and numbers into folder; return both.

    Raises:
        AzimutError: The folder or a file cannot be written.

    """
    folder = Path(folder)
    metrics = measure(data)
    plots = write_plots(data, folder)
    try:
        (folder / 'summary.txt').write_text('\n'.join(metrics.lines()) + '\n', encoding='utf-8')
        (folder / 'metrics.json').write_text(
            json.dumps({'source': data.source, **metrics.as_dict()}, indent=2) + '\n',
            encoding='utf-8',
        )
    except OSError as error:
        raise AzimutError(f'{folder}: cannot write the summary: {error}') from error
    return metrics, plots
