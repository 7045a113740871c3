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

from azimut_force_guide.core.mode1 import clamp_to_mode1
import pytest


@pytest.mark.parametrize(
    ('v', 'w', 'expected', 'clamped'),
    [
        (0.5, 0.2, 0.2, False),
        (0.5, 2.0, 1.0, True),
        (-0.5, -3.0, -1.0, True),
        (0.0, 0.3, 0.0, True),
        (0.25, -0.5, -0.5, False),
    ],
)
def test_clamp(v, w, expected, clamped):
    result, was_clamped = clamp_to_mode1(v, w, 0.5)
    assert result == pytest.approx(expected)
    assert was_clamped is clamped


def test_icr_never_nearer_than_rho_min():
    for v in (-1.0, -0.1, 0.05, 0.7):
        for w in (-5.0, -0.01, 0.0, 0.3, 9.0):
            clamped, _ = clamp_to_mode1(v, w, 0.8)
            if clamped != 0:
                assert abs(v / clamped) >= 0.8 - 1e-12
