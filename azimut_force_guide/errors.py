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
The one errors module of azimut_force_guide.

Every error the package raises on purpose derives from :class:`AzimutError`, so a caller (a node's
``main()``, the command line) can catch the package's own failures without swallowing programming
errors. OSError and can.CanError are translated into these at the boundary, with context.
"""

from __future__ import annotations

__all__ = [
    'AzimutError',
    'BusError',
    'CanLogError',
    'CodecError',
    'ConfigError',
    'OutputClosedError',
    'ParamsFileError',
]


class AzimutError(Exception):
    """Base class of every error raised by azimut_force_guide."""


class ConfigError(AzimutError, ValueError):
    """
    A configuration value (robot geometry, pipeline parameter) is invalid.

    Attributes:
        parameter: The ROS parameter name the value belongs to, or '' for a cross-check.

    """

    def __init__(self, parameter: str, message: str) -> None:
        self.parameter = parameter
        self.message = message
        super().__init__(f'{parameter}: {message}' if parameter else message)


class ParamsFileError(AzimutError):
    """
    A ROS 2 parameters file cannot be read or holds a bad parameter.

    Attributes:
        path: The file.
        parameter: The offending parameter name, '' when the file itself is at fault.
        line: 1-based line of the offending value when known, else None.

    """

    def __init__(self, path: str, message: str, parameter: str = '', line: int | None = None):
        self.path = path
        self.parameter = parameter
        self.line = line
        where = f'{path}:{line}' if line is not None else str(path)
        what = f'parameter {parameter!r}: ' if parameter else ''
        super().__init__(f'{where}: {what}{message}')


class CanLogError(AzimutError):
    """
    A candump log cannot be read, or one of its lines is not a candump frame.

    Attributes:
        path: The log file.
        line: 1-based line number, or None when the file itself is at fault.

    """

    def __init__(self, path: str, message: str, line: int | None = None) -> None:
        self.path = path
        self.line = line
        where = f'{path}:{line}' if line is not None else str(path)
        super().__init__(f'{where}: {message}')


class OutputClosedError(AzimutError):
    """
    The reader of the output went away (a closed pipe, as ``| head`` does).

    What was written stands; the rest is not wanted. Not a failure of the input: the command
    line exits quietly with ``exit_code``.
    """

    # The status of a program that SIGPIPE ended (128 + 13), as `seq 9999 | head` reports it.
    exit_code = 141


class CodecError(AzimutError, ValueError):
    """A CAN frame cannot be encoded (value out of the DBC's range) or decoded."""


class BusError(AzimutError):
    """The CAN bus cannot be opened, read or written (wraps OSError / can.CanError)."""
