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
Diagnostics as data, free of ROS: what a node reports in /diagnostics.

The levels are diagnostic_msgs/DiagnosticStatus's (OK 0, WARN 1, ERROR 2, STALE 3); the nodes
turn each :class:`Status` into that message (nodes/messages.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

__all__ = ['ERROR', 'OK', 'STALE', 'Status', 'WARN', 'key_values']

OK, WARN, ERROR, STALE = 0, 1, 2, 3


@dataclass(frozen=True)
class Status:
    """One diagnostic status: level, name, message, hardware id and key values."""

    level: int
    name: str
    message: str
    hardware_id: str = ''
    values: tuple[tuple[str, str], ...] = ()


def key_values(items: Mapping[str, object]) -> tuple[tuple[str, str], ...]:
    """Turn name -> value into the sorted (key, text) pairs of a Status."""
    return tuple((str(k), str(v)) for k, v in sorted(items.items()))
