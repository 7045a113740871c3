"""Locate the package's installed files (config/) in a source tree, a pip or a colcon install."""

from __future__ import annotations

import os
from pathlib import Path
import sys

from azimut_force_guide.errors import AzimutError

__all__ = ['PACKAGE_NAME', 'config_file', 'package_data_file']

PACKAGE_NAME = 'azimut_force_guide'


def config_file(name: str) -> Path:
    """Find ``config/<name>``: the source tree, then share/ of this prefix, then of ament's.

    Raises:
        AzimutError: When it is nowhere (names every place looked at).
    """
    candidates = [Path(__file__).resolve().parents[1] / 'config' / name]
    candidates.append(Path(sys.prefix) / 'share' / PACKAGE_NAME / 'config' / name)
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / 'share' / PACKAGE_NAME / 'config' / name)
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise AzimutError(f'cannot find config/{name}; looked in: ' + ', '.join(map(str, candidates)))


def package_data_file(name: str) -> Path:
    """A file shipped inside the Python package (azimut_force_guide/data/<name>)."""
    return Path(__file__).resolve().parent / 'data' / name
