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

"""Gnomonic projection: the hemisphere rule, the hold while stopped, and round trips."""

import math

from azimut_force_guide.core.icr import icr_to_twist, STOPPED_NORM, twist_to_icr
from hypothesis import example, given
from hypothesis import strategies as st
import numpy as np
import pytest

speeds = st.floats(-2.0, 2.0, allow_nan=False)


def test_straight_forward_is_x1_with_negative_rate():
    icr = twist_to_icr(0.3, 0.0, 1.0, 0.0)
    assert (icr.icr_x, icr.icr_z, icr.rate) == (1.0, 0.0, -0.3)
    assert icr.rho_m == math.inf and icr.gamma_rad == 0.0


def test_straight_backward_is_x1_with_positive_rate():
    icr = twist_to_icr(-0.3, 0.0, 1.0, 0.0)
    assert (icr.icr_x, icr.icr_z, icr.rate) == (1.0, 0.0, 0.3)


def test_forward_left_turn_puts_the_icr_on_the_left():
    v, w = 0.4, 0.2  # ICR at y = v / w = 2 m
    icr = twist_to_icr(v, w, 1.0, 0.0)
    assert icr.icr_z > 0
    assert icr.rho_m == pytest.approx(2.0)
    assert icr.gamma_rad == 0.0  # (X, Z) = (-v, -w) / n flipped into the upper half: X > 0
    assert icr.rate == pytest.approx(-math.hypot(v, w))


def test_forward_right_turn_puts_the_icr_on_the_right():
    icr = twist_to_icr(0.4, -0.2, 1.0, 0.0)
    assert icr.rho_m == pytest.approx(-2.0)
    assert icr.gamma_rad == math.pi
    assert icr.rate == pytest.approx(math.hypot(0.4, 0.2))


def test_hold_while_stopped():
    icr = twist_to_icr(STOPPED_NORM / 10, 0.0, 0.6, 0.8)
    assert (icr.icr_x, icr.icr_z, icr.rate) == (0.6, 0.8, 0.0)
    assert icr.stopped
    assert icr.rho_m == pytest.approx(0.75) and icr.gamma_rad == 0.0


@given(speeds, speeds)
@example(1.9999999999999998, 1.1125369292536007e-308)  # rho inf, v / w finite
def test_invariants_and_round_trip(v, w):
    icr = twist_to_icr(v, w, 1.0, 0.0)
    assert icr.icr_z >= 0.0
    if math.hypot(v, w) < STOPPED_NORM:
        assert icr.rate == 0.0
        return
    assert icr.icr_x**2 + icr.icr_z**2 == pytest.approx(1.0)
    back_v, back_w = icr_to_twist(icr.icr_x, icr.icr_z, icr.rate)
    assert back_v == pytest.approx(v, abs=1e-12)
    assert back_w == pytest.approx(w, abs=1e-12)
    if icr.icr_z > 0:
        assert icr.gamma_rad == (0.0 if icr.icr_x >= 0 else math.pi)
        with np.errstate(over='ignore'):
            ratio = np.float64(v) / np.float64(w)
        if abs(ratio) < 1e300:
            assert icr.rho_m == pytest.approx(v / w, rel=1e-9)
        else:
            # An ICR beyond 1e300 m is a straight line. rho = X / Z is computed from the
            # projected Z, a subnormal number here (fewer significant bits), so it may
            # overflow to inf where v / w stays finite, or the other way round.
            assert abs(icr.rho_m) > 1e299
