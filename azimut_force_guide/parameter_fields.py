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
Each parameter is declared once, as a field of the frozen config dataclass that uses it.

A field made by :func:`parameter` carries what the ROS parameter needs (description with its
unit, range, read-only, length); its name, default and type are the field's own. Everything
else derives from the fields: the ROS descriptors (nodes/ros_common.py), the validation of
every value (:func:`check_value`, the same in a node, in a parameters file and in the
dataclass itself), the parameters file (params-file), the README's table, and the config
objects a node builds from its values (:func:`build`). A config that needs another's parameter
names it with :func:`same_as` instead of declaring it again; a field whose type is a config
dataclass contributes that class's parameters (the robot's geometry inside the pipeline's).

ROS-free: the standard library only.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
import dataclasses
from dataclasses import dataclass
import math
import typing

from azimut_force_guide.errors import ConfigError

__all__ = [
    'BOOL',
    'DOUBLE',
    'DOUBLE_ARRAY',
    'INTEGER',
    'STRING',
    'STRING_ARRAY',
    'ParameterSpec',
    'build',
    'check_fields',
    'check_value',
    'parameter',
    'same_as',
    'specs_of',
]

DOUBLE = 'double'
INTEGER = 'integer'
DOUBLE_ARRAY = 'double_array'
STRING = 'string'
STRING_ARRAY = 'string_array'
BOOL = 'bool'

_KEY = 'azimut_force_guide.parameter'
_KINDS = {
    float: DOUBLE,
    int: INTEGER,
    str: STRING,
    bool: BOOL,
    tuple[float, ...]: DOUBLE_ARRAY,
    tuple[str, ...]: STRING_ARRAY,
}


@dataclass(frozen=True)
class ParameterSpec:
    """
    One ROS parameter: name, type, default, range and meaning.

    Attributes:
        name: ROS parameter name (units in the name).
        kind: DOUBLE, INTEGER, DOUBLE_ARRAY, STRING, STRING_ARRAY or BOOL.
        default: Default value (arrays as lists, as ROS gives them).
        description: What it is, with its unit (shown by ``ros2 param describe``).
        minimum: Inclusive lower bound of a number (of every element for arrays), or None.
        maximum: Inclusive upper bound, or None.
        read_only: A change needs a restart.
        length: Required length of an array parameter, or None.
        choices: The values a string may take, or None for any.

    """

    name: str
    kind: str
    default: object
    description: str
    minimum: float | None = None
    maximum: float | None = None
    read_only: bool = False
    length: int | None = None
    choices: tuple[str, ...] | None = None


@dataclass(frozen=True)
class _Declaration:
    description: str
    minimum: float | None
    maximum: float | None
    read_only: bool
    length: int | None
    choices: tuple[str, ...] | None


def parameter(
    default,
    description: str,
    minimum: float | None = None,
    maximum: float | None = None,
    *,
    read_only: bool = False,
    length: int | None = None,
    choices: tuple[str, ...] | None = None,
):
    """
    Declare a field that is a ROS parameter; use the result as the field's default.

    Args:
        default: The default value (a tuple for an array).
        description: What it is, with its unit, as ``ros2 param describe`` shows it.
        minimum: Inclusive lower bound of a number (of each element of an array).
        maximum: Inclusive upper bound.
        read_only: Only settable at start (rates, geometry, safety thresholds).
        length: Required length of an array.
        choices: The values a string may take.

    """
    declaration = _Declaration(description, minimum, maximum, read_only, length, choices)
    return dataclasses.field(default=default, metadata={_KEY: declaration})


def same_as(owner: type, name: str):
    """Use another config's parameter in this one (declared there, the same default)."""
    declared = _field(owner, name)
    return dataclasses.field(default=declared.default, metadata=dict(declared.metadata))


def _field(owner: type, name: str) -> dataclasses.Field:
    for candidate in dataclasses.fields(owner):
        if candidate.name == name and _KEY in candidate.metadata:
            return candidate
    raise KeyError(f'{owner.__name__} declares no parameter {name!r}')


def _walk(cls: type) -> Iterator[tuple[dataclasses.Field, type]]:
    """Yield (field, resolved type) of every field, nested configs' fields in their place."""
    hints = typing.get_type_hints(cls)
    for item in dataclasses.fields(cls):
        kind = hints[item.name]
        if _KEY in item.metadata:
            yield item, kind
        elif dataclasses.is_dataclass(kind) and _declares(kind):
            yield from _walk(kind)


def _declares(cls: type) -> bool:
    return any(True for _ in _walk(cls))


def _spec(item: dataclasses.Field, kind: type) -> ParameterSpec:
    declaration = item.metadata[_KEY]
    if kind not in _KINDS:
        raise TypeError(f'parameter {item.name}: no ROS type for {kind}')
    default = item.default
    return ParameterSpec(
        name=item.name,
        kind=_KINDS[kind],
        default=list(default) if isinstance(default, tuple) else default,
        description=declaration.description,
        minimum=declaration.minimum,
        maximum=declaration.maximum,
        read_only=declaration.read_only,
        length=declaration.length,
        choices=declaration.choices,
    )


def specs_of(*classes: type) -> tuple[ParameterSpec, ...]:
    """Give the parameters of config classes, in declaration order, each name once."""
    specs: dict[str, ParameterSpec] = {}
    for cls in classes:
        for item, kind in _walk(cls):
            specs.setdefault(item.name, _spec(item, kind))
    return tuple(specs.values())


def build(cls: type, values: Mapping[str, object]):
    """
    Build a config from parameter values (missing names take the declared defaults).

    Nested configs are built from the same values; arrays become tuples. The config's own
    checks run (:func:`check_fields` and its cross-checks).

    Raises:
        ConfigError: A value is invalid or the set does not fit together.

    """
    hints = typing.get_type_hints(cls)
    arguments = {}
    for item in dataclasses.fields(cls):
        if not item.init:
            continue
        kind = hints[item.name]
        if _KEY in item.metadata:
            if item.name in values:
                value = values[item.name]
                arguments[item.name] = tuple(value) if isinstance(value, list) else value
        elif dataclasses.is_dataclass(kind) and _declares(kind):
            arguments[item.name] = build(kind, values)
    return cls(**arguments)


def check_fields(config) -> None:
    """
    Check every declared field of a config against its declaration (call in __post_init__).

    Raises:
        ConfigError: Naming the first field that is wrong.

    """
    hints = typing.get_type_hints(type(config))
    for item in dataclasses.fields(config):
        if _KEY not in item.metadata:
            continue
        spec = _spec(item, hints[item.name])
        value = getattr(config, item.name)
        # Python callers may write 100 for 100.0 (a parameters file may not: check_value).
        if spec.kind == DOUBLE and _number(value, True):
            value = float(value)
        elif spec.kind == DOUBLE_ARRAY and isinstance(value, (list, tuple)):
            value = [float(v) if _number(v, True) else v for v in value]
        checked = check_value(spec, value)
        checked = tuple(checked) if isinstance(checked, list) else checked
        object.__setattr__(config, item.name, checked)


def _number(value: object, integer: bool) -> bool:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    return isinstance(value, int) if integer else isinstance(value, float)


def check_value(spec: ParameterSpec, value: object) -> object:
    """
    Check a value against a spec and return it in the spec's type.

    Types are ROS 2's: an integer is not a double (a parameters file must say ``100.0``, as
    rclpy demands, so a file means the same to a node and to the replay), and a bool is never
    a number.

    Raises:
        ConfigError: Wrong type, wrong length or out of range, with the expected form.

    """
    if spec.kind in (DOUBLE, INTEGER):
        if not _number(value, spec.kind == INTEGER):
            hint = ' (write it with a decimal point)' if _number(value, True) else ''
            raise ConfigError(spec.name, f'expected {spec.kind}, got {_describe(value)}{hint}')
        try:
            checked = int(value) if spec.kind == INTEGER else float(value)
        except OverflowError:
            raise ConfigError(spec.name, f'{value} is far outside the allowed range') from None
        _check_range(spec, checked)
        return checked
    if spec.kind == DOUBLE_ARRAY:
        if not isinstance(value, (list, tuple)) or not all(_number(v, False) for v in value):
            raise ConfigError(
                spec.name,
                f'expected a list of doubles (with decimal points), got {_describe(value)}',
            )
        if spec.length is not None and len(value) != spec.length:
            raise ConfigError(
                spec.name, f'expected {spec.length} values, got {len(value)}: {list(value)}'
            )
        try:
            checked = [float(v) for v in value]
        except OverflowError:
            raise ConfigError(spec.name, 'a value is far outside the allowed range') from None
        for element in checked:
            _check_range(spec, element)
        return checked
    if spec.kind == STRING_ARRAY:
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ConfigError(spec.name, f'expected a list of strings, got {_describe(value)}')
        if spec.length is not None and len(value) != spec.length:
            raise ConfigError(spec.name, f'expected {spec.length} names, got {len(value)}')
        return list(value)
    if spec.kind == STRING:
        if not isinstance(value, str):
            raise ConfigError(spec.name, f'expected string, got {_describe(value)}')
        if spec.choices is not None and value not in spec.choices:
            raise ConfigError(
                spec.name, f'{value!r} is not one of {", ".join(map(repr, spec.choices))}'
            )
        return value
    if not isinstance(value, bool):
        raise ConfigError(spec.name, f'expected bool, got {_describe(value)}')
    return value


def _check_range(spec: ParameterSpec, value: float) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(spec.name, f'must be finite, got {value}')
    if (spec.minimum is not None and value < spec.minimum) or (
        spec.maximum is not None and value > spec.maximum
    ):
        raise ConfigError(
            spec.name, f'{value} is outside the allowed range [{spec.minimum}, {spec.maximum}]'
        )


def _describe(value: object) -> str:
    kind = {bool: 'bool', int: 'integer', float: 'double', str: 'string', list: 'list'}.get(
        type(value), type(value).__name__
    )
    return f'{kind} {value!r}'
