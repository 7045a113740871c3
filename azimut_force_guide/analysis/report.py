"""A trial's report folder: the plots, summary.txt and metrics.json (the demo and analyze)."""

from __future__ import annotations

import json
import os
from pathlib import Path

from azimut_force_guide.analysis.metrics import TrialMetrics, measure
from azimut_force_guide.analysis.plots import write_plots
from azimut_force_guide.analysis.trial_data import TrialData
from azimut_force_guide.errors import AzimutError

__all__ = ['write_report']


def write_report(data: TrialData, folder: str | os.PathLike) -> tuple[TrialMetrics, list[Path]]:
    """Measure the trial, write its plots and numbers into folder; return both.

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
