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

"""Torque tare: the offsets averaged at enable are subtracted, within a friction-sized limit."""

from azimut_force_guide.core.tare import TorqueTare
import numpy as np
import pytest


def test_offsets_are_averaged_then_subtracted():
    tare = TorqueTare(samples=4, limit_nm=0.15)
    offset = np.array([0.05, -0.04, 0.02, 0.0])
    tare.start()
    for k in range(4):
        assert tare.collecting
        # While collecting the previous offset (none yet) applies.
        np.testing.assert_array_equal(
            tare.step(offset + 0.01 * (-1) ** k), offset + 0.01 * (-1) ** k
        )
    assert not tare.collecting
    np.testing.assert_allclose(tare.offset_nm, offset, atol=1e-15)
    np.testing.assert_allclose(tare.step(offset + 1.0), np.ones(4), atol=1e-15)


def test_a_hand_at_enable_is_not_tared_away():
    tare = TorqueTare(samples=2, limit_nm=0.15)
    tare.start()
    push = np.array([-0.5, -0.5, 0.5, 0.5])
    tare.step(push)
    tare.step(push)
    np.testing.assert_array_equal(tare.offset_nm, [-0.15, -0.15, 0.15, 0.15])


def test_no_samples_means_no_tare():
    tare = TorqueTare(samples=0, limit_nm=0.15)
    tare.start()
    assert not tare.collecting
    np.testing.assert_array_equal(tare.step(np.full(4, 0.1)), np.full(4, 0.1))


def test_a_new_enable_measures_again():
    tare = TorqueTare(samples=1, limit_nm=1.0)
    tare.start()
    tare.step(np.full(4, 0.1))
    tare.start()
    tare.step(np.full(4, -0.2))
    assert tare.offset_nm == pytest.approx(np.full(4, -0.2))


def test_a_block_tares_as_its_steps_do():
    rng = np.random.default_rng(5)
    torque = 0.05 + 0.01 * rng.normal(size=(12, 4))
    one, block = TorqueTare(samples=5, limit_nm=0.15), TorqueTare(samples=5, limit_nm=0.15)
    one.start()
    block.start()
    expected = np.array([one.step(row) for row in torque])
    first, collecting_first = block.step_block(torque[:3])
    rest, collecting_rest = block.step_block(torque[3:])
    np.testing.assert_array_equal(np.concatenate([first, rest]), expected)
    assert np.concatenate([collecting_first, collecting_rest]).tolist() == [True] * 5 + [False] * 7
    np.testing.assert_array_equal(block.offset_nm, one.offset_nm)
