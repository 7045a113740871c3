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
Straight-line decoders and encoders, written out at load time from the DBC's field tables.

A table-driven loop over a message's signals costs a tuple unpack, a kwargs dict and a type
call per signal; on the control path, where every sample meets a cold cache, that is most of a
frame's decode. Here each message gets one function whose shifts, masks, scales and bounds are
constants of its code: the same arithmetic in the same order, so the same floats bit for bit
(tests compare it with cantools on every fixture frame and on random payloads). The source
comes only from the tables that codec.py derives from the DBC, never from outside text: every
constant is a number checked here, every name an identifier of the record type.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import dataclasses
import math

__all__ = ['decoder', 'encoder']


def _number(value) -> str:
    """Source text of a constant: ints and finite floats only (their repr reads back exactly)."""
    if value.__class__ is int or (value.__class__ is float and math.isfinite(value)):
        return repr(value)
    raise TypeError(f'not a plain finite number: {value!r}')


def _identifier(name: str) -> str:
    if not name.isidentifier():
        raise ValueError(f'not a field name: {name!r}')
    return name


def _compile(source: str, name: str, namespace: dict) -> Callable:
    exec(compile(source, f'<{name}>', 'exec'), namespace)  # noqa: S102 (see module docstring)
    return namespace[name]


def decoder(
    record_type: type,
    fast: Sequence[tuple],
    wheel: int | None,
    check_ranges: bool,
    fallback: Callable[[bytes], object],
) -> Callable[[bytes], object]:
    """
    Write out the decoder of one message.

    Args:
        record_type: The record (a dataclass) it makes; its fields are the table's, plus
            ``wheel`` for the per-wheel messages.
        fast: Per field, (name, start bit, mask, sign bit, scale, offset, lowest and highest
            accepted value or None, type: bool, int or float), as codec.py derives it.
        wheel: The wheel index of a per-wheel message, else None.
        check_ranges: A value outside its bounds goes to ``fallback`` (which raises).
        fallback: The reference decoder, called with the payload for anything out of bounds.

    Returns:
        A function of the 8 payload bytes giving the record.

    """
    lines = ['def decode(data):', "    word = from_bytes(data, 'little')"]
    values = {}
    if wheel is not None:
        values['wheel'] = _number(wheel)
    for k, (name, start, mask, sign, scale, offset, low, high, kind) in enumerate(fast):
        raw, value = f'raw{k}', f'value{k}'
        lines.append(f'    {raw} = (word >> {_number(start)}) & {_number(mask)}')
        if sign:
            lines.append(f'    if {raw} & {_number(sign)}:')
            lines.append(f'        {raw} -= {_number(mask + 1)}')
        lines.append(f'    {value} = {raw} * {_number(scale)} + {_number(offset)}')
        bounds = []
        if check_ranges and low is not None:
            bounds.append(f'{value} < {_number(low)}')
        if check_ranges and high is not None:
            bounds.append(f'{value} > {_number(high)}')
        if bounds:
            lines.append(f'    if {" or ".join(bounds)}:')
            lines.append('        return fallback(data)')
        kinds = {bool: 'bool', int: 'int', float: 'float'}
        values[_identifier(name)] = f'{kinds[kind]}({value})'
    order = [f.name for f in dataclasses.fields(record_type)]
    if sorted(order) != sorted(values):
        raise ValueError(f'{record_type.__name__} fields {order} != the table {list(values)}')
    if _plain_fields(record_type):
        # Every field given here, and an __init__ that would only store them: the instance's
        # dict is made at once, not by one object.__setattr__ call per field of a frozen
        # dataclass (a STEER_STATE frame's decode: 2.40 -> 1.90 us, measured warm).
        items = ', '.join(f'{name!r}: {values[name]}' for name in order)
        lines.append('    made = new(record)')
        lines.append(f"    set_attribute(made, '__dict__', {{{items}}})")
        lines.append('    return made')
    else:
        lines.append(f'    return record({", ".join(values[name] for name in order)})')
    namespace = {
        'from_bytes': int.from_bytes,
        'fallback': fallback,
        'record': record_type,
        'new': object.__new__,
        'set_attribute': object.__setattr__,
    }
    return _compile('\n'.join(lines), 'decode', namespace)


def _plain_fields(record_type: type) -> bool:
    """Tell whether the dataclass's __init__ only stores its fields (in its instance dict)."""
    params = record_type.__dataclass_params__
    return (
        params.init
        and not hasattr(record_type, '__post_init__')
        and '__slots__' not in vars(record_type)
        and all(f.init for f in dataclasses.fields(record_type))
    )


def encoder(
    packing: Sequence[tuple], length: int, fallback: Callable[[object], bytes]
) -> Callable[[object], bytes]:
    """
    Write out the encoder of one message.

    Args:
        packing: Per field, (name, start bit, mask, lowest and highest raw value, lowest and
            highest accepted value, the scaled-to-raw conversion), as codec.py derives it:
            None for ``round(value)``, (offset, scale) for ``round((value - offset) /
            scale)`` (written out, as cantools computes them), else a function.
        length: The payload's length, bytes.
        fallback: The reference encoder, called with the record for anything unusual (not a
            plain number, out of range, NaN): it encodes it or refuses it in its own words.

    Returns:
        A function of the record giving the payload bytes.

    """
    lines = ['def encode(record):', '    word = 0']
    namespace = {'fallback': fallback, 'NUMBERS': (float, int, bool)}
    for k, (name, start, mask, raw_low, raw_high, low, high, to_raw) in enumerate(packing):
        value, raw = f'value{k}', f'raw{k}'
        if to_raw is None:
            conversion = f'round({value})'
        elif isinstance(to_raw, tuple):
            offset, scale = to_raw
            conversion = f'round(({value} - {_number(offset)}) / {_number(scale)})'
        else:
            namespace[f'to_raw{k}'] = to_raw
            conversion = f'to_raw{k}({value})'
        # The bounds may be infinite (no range in the DBC): names, not literals.
        namespace[f'low{k}'], namespace[f'high{k}'] = float(low), float(high)
        lines += [
            f'    {value} = record.{_identifier(name)}',
            f'    if {value}.__class__ not in NUMBERS or not low{k} <= {value} <= high{k}:',
            '        return fallback(record)',
            f'    {raw} = {conversion}',
            f'    if not {_number(raw_low)} <= {raw} <= {_number(raw_high)}:',
            '        return fallback(record)',
            f'    word |= ({raw} & {_number(mask)}) << {_number(start)}',
        ]
    lines.append(f"    return word.to_bytes({_number(length)}, 'little')")
    return _compile('\n'.join(lines), 'encode', namespace)
