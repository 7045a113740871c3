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

"""Admittance ZOH discretisation against the continuous step response at sample instants."""

import math

from azimut_force_guide.core.admittance import admittance_step, AdmittanceCoefficients
import numpy as np
import pytest


@pytest.mark.parametrize('rate_hz', [50.0, 100.0, 500.0])
def test_step_response_hits_continuous_solution_at_samples(rate_hz):
    mass, damping, inertia, rot_damping = 10.0, 9.0, 5.0, 30.0
    dt = 1 / rate_hz
    coefficients = AdmittanceCoefficients.from_physical(mass, damping, inertia, rot_damping, dt)
    force, torque = 20.0, 3.0
    v = w = 0.0
    for k in range(1, int(5 * rate_hz) + 1):
        v, w = admittance_step(v, w, force, torque, coefficients)
        t = k * dt
        assert v == pytest.approx(force / damping * (1 - math.exp(-damping * t / mass)), rel=1e-9)
        assert w == pytest.approx(
            torque / rot_damping * (1 - math.exp(-rot_damping * t / inertia)), rel=1e-9
        )


def test_free_decay_and_no_input_no_motion():
    coefficients = AdmittanceCoefficients.from_physical(10.0, 9.0, 5.0, 30.0, 0.01)
    assert admittance_step(0.0, 0.0, 0.0, 0.0, coefficients) == (0.0, 0.0)
    v, w = admittance_step(1.0, -0.5, 0.0, 0.0, coefficients)
    assert v == pytest.approx(math.exp(-9.0 * 0.01 / 10.0))
    assert w == pytest.approx(-0.5 * math.exp(-30.0 * 0.01 / 5.0))


def test_steady_state_is_force_over_damping():
    coefficients = AdmittanceCoefficients.from_physical(10.0, 9.0, 5.0, 30.0, 0.01)
    v, w = 0.0, 0.0
    for _ in range(20000):
        v, w = admittance_step(v, w, 9.0, -6.0, coefficients)
    np.testing.assert_allclose([v, w], [1.0, -0.2], rtol=1e-12)
