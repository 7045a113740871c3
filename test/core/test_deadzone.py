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

from azimut_force_guide.core.deadzone import dead_zone, dead_zone_values
from hypothesis import given
from hypothesis import strategies as st
import numpy as np
import pytest


def test_inside_band_is_zero_and_outside_is_shifted():
    torque = np.array([-0.3, -0.1, -0.05, 0.0, 0.05, 0.1, 0.25])
    np.testing.assert_allclose(dead_zone(torque, 0.1), [-0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.15])


def test_continuous_at_band_edge():
    edge = dead_zone(np.array([0.1 - 1e-12, 0.1 + 1e-12]), 0.1)
    assert np.all(np.abs(edge) < 1e-11)


def test_zero_band_is_identity_and_out_is_used():
    torque = np.array([-1.5, 0.2, 3.0, 0.0])
    out = np.empty(4)
    result = dead_zone(torque, 0.0, out=out)
    assert result is out
    np.testing.assert_array_equal(result, torque)


@pytest.mark.parametrize('band', [0.0, 0.1, 2.0])
def test_odd_and_never_grows(band):
    torque = np.linspace(-5, 5, 101)
    result = dead_zone(torque, band)
    np.testing.assert_allclose(result, -dead_zone(-torque, band))
    assert np.all(np.abs(result) <= np.abs(torque))


@given(
    st.lists(st.floats(allow_nan=False), min_size=4, max_size=4),
    st.floats(0.0, 10.0),
)
def test_the_plain_float_dead_zone_is_the_array_one_bit_for_bit(torque, band):
    expected = dead_zone(np.array(torque), band).tolist()
    assert list(map(repr, dead_zone_values(torque, band))) == list(map(repr, expected))
