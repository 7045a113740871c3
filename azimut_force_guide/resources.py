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

"""Locate the package's installed files (config/) in a source tree, a pip or a colcon install."""

from __future__ import annotations

import os
from pathlib import Path
import sys

from azimut_force_guide.errors import AzimutError

__all__ = ['PACKAGE_NAME', 'config_file', 'course_file', 'package_data_file']

PACKAGE_NAME = 'azimut_force_guide'


def config_file(name: str) -> Path:
    """
    Find ``config/<name>``: the source tree, then share/ of this prefix, then of ament's.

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
    """Find a file shipped inside the Python package (azimut_force_guide/data/<name>)."""
    return Path(__file__).resolve().parent / 'data' / name


def course_file(name_or_path: str) -> Path:
    """
    Find a course: a YAML path as given, or a name under config/courses/ ('paper_fig12').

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
