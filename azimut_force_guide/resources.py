"""Locate the package's installed files (config/) in a source tree, a pip or a colcon install."""

from __future__ import annotations

import os
from pathlib import Path
import sys

from azimut_force_guide.errors import AzimutError

__all__ = ['PACKAGE_NAME', 'config_file', 'course_file', 'package_data_file']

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


def course_file(name_or_path: str) -> Path:
    """A course: a YAML path as given, or a name under config/courses/ ('paper_fig12').

    Raises:
        AzimutError: No such file or course (lists the shipped courses).
    """
    if name_or_path.endswith(('.yaml', '.yml')) or os.sep in name_or_path:
        path = Path(name_or_path)
        if not path.is_file():
            raise AzimutError(f'course {name_or_path}: no such file')
        return path
    try:
        return config_file(f'courses/{name_or_path}.yaml')
    except AzimutError:
        folder = config_file('courses/paper_fig12.yaml').parent
        known = ', '.join(sorted(p.stem for p in folder.glob('*.yaml')))
        raise AzimutError(f'unknown course {name_or_path!r}; shipped courses: {known}') from None
