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

"""The written-out decoders make the records their own __init__ would (tables made by hand)."""

import dataclasses

from azimut_force_guide.protocol import generated
import pytest

# Two fields: an unsigned byte scaled by 0.5, and a signed byte (bits 8-15).
TABLE = (
    ('speed', 0, 0xFF, 0, 0.5, 0.0, None, None, float),
    ('count', 8, 0xFF, 0x80, 1, 0, None, None, int),
)
PAYLOAD = bytes([7, 0xFE, 0, 0, 0, 0, 0, 0])  # speed 3.5, count -2


@dataclasses.dataclass(frozen=True)
class Plain:
    speed: float
    count: int


@dataclasses.dataclass(frozen=True)
class Checked:
    speed: float
    count: int

    def __post_init__(self):
        if self.count < 0:
            raise ValueError('negative count')


def refuse(data):
    raise AssertionError('no field is out of range here')


def test_a_plain_record_is_equal_in_every_way_to_the_one_its_init_makes():
    record = generated.decoder(Plain, TABLE, None, True, refuse)(PAYLOAD)
    expected = Plain(3.5, -2)
    assert record == expected and hash(record) == hash(expected)
    assert repr(record) == repr(expected) and vars(record) == vars(expected)
    assert type(record) is Plain
    with pytest.raises(dataclasses.FrozenInstanceError):
        record.speed = 1.0


def test_a_record_whose_init_does_more_than_store_goes_through_it():
    decode = generated.decoder(Checked, TABLE, None, True, refuse)
    with pytest.raises(ValueError, match='negative count'):
        decode(PAYLOAD)
    assert decode(bytes([7, 2, 0, 0, 0, 0, 0, 0])) == Checked(3.5, 2)


def test_a_table_that_is_not_the_records_fields_is_refused():
    with pytest.raises(ValueError, match='fields'):
        generated.decoder(Plain, TABLE[:1], None, True, refuse)
