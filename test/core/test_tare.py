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

"""Torque tare: offsets averaged at enable are subtracted; a tare that adds up to a push is not."""

from azimut_force_guide.core.geometry import RobotGeometry
from azimut_force_guide.core.tare import TareBounds, TorqueTare
import numpy as np
import pytest

D_M = 0.0875  # the contact offset of every wheel (signs +, +, -, -)
STRAIGHT = np.zeros(4)


def push_torques(force_x_n: float) -> np.ndarray:
    """Give the DEA torques of a push straight ahead, wheels straight: tau_i = -d_i F / 4."""
    d = np.array(RobotGeometry().wheel_contact_offset_m)
    return -d * force_x_n / 4


def robot_tare(samples: int = 2) -> TorqueTare:
    """Make a tare with bounds 0.05 N m a wheel, 1.5 N, 0.6 N m, steady to 0.02 N m."""
    return TorqueTare(samples, TareBounds(0.05, 1.5, 0.6, 0.02))


def test_offsets_are_averaged_then_subtracted():
    tare = robot_tare(samples=4)
    offset = np.array([0.03, -0.04, 0.02, 0.0])
    tare.start()
    for k in range(4):
        assert tare.collecting
        # While collecting the previous offset (none yet) applies.
        reading = offset + 0.01 * (-1) ** k
        np.testing.assert_array_equal(tare.step(reading, STRAIGHT), reading)
    assert not tare.collecting and tare.refusals == 0
    np.testing.assert_allclose(tare.offset_nm, offset, atol=1e-15)
    np.testing.assert_allclose(tare.step(offset + 1.0, STRAIGHT), np.ones(4), atol=1e-15)


def test_a_push_at_enable_is_refused_and_measured_again():
    tare = robot_tare()
    tare.start()
    for _ in range(2):
        tare.step(push_torques(8.0), STRAIGHT)
    # 0.175 N m a wheel, clipped to 0.05: 4 x 0.05 / 0.0875 = 2.29 N, above 1.5 N.
    assert tare.collecting and tare.refusals == 1
    assert tare.refused_wrench.force_x_n == pytest.approx(4 * 0.05 / D_M)
    np.testing.assert_array_equal(tare.offset_nm, np.zeros(4))
    # The hand lets go: the next window is the DEAs' own.
    tare.step(np.full(4, 0.01), STRAIGHT)
    tare.step(np.full(4, 0.01), STRAIGHT)
    assert not tare.collecting and tare.refusals == 1
    np.testing.assert_allclose(tare.offset_nm, np.full(4, 0.01))


def test_a_push_smaller_than_the_force_bound_is_taken_and_leaves_less_than_it():
    tare = robot_tare()
    tare.start()
    for _ in range(2):
        tare.step(push_torques(1.2), STRAIGHT)
    assert not tare.collecting and tare.refusals == 0
    np.testing.assert_allclose(tare.offset_nm, push_torques(1.2))


def test_wheels_straining_against_each_other_add_up_to_no_wrench_and_are_clipped():
    # Stopped wheels pulling against each other (the simulator reads up to 5 N m a wheel).
    strain = np.array([3.0, -3.0, -3.0, 3.0])
    tare = robot_tare()
    tare.start()
    tare.step(strain, STRAIGHT)
    tare.step(strain, STRAIGHT)
    assert not tare.collecting and tare.refusals == 0
    np.testing.assert_array_equal(tare.offset_nm, [0.05, -0.05, -0.05, 0.05])


def test_a_twist_at_enable_is_refused_on_its_torque():
    # Equal torques, wheels straight: no force (the rolling forces cancel), and a torque of
    # sum(tau) plus the moments sum(tau y / d) = 4 t (1 + y / d), y = 0.18195 m.
    tare = robot_tare()
    tare.start()
    for _ in range(2):
        tare.step(np.full(4, 0.05), STRAIGHT)
    assert tare.refusals == 1
    assert tare.refused_wrench.torque_z_nm == pytest.approx(0.2 * (1 + 0.18195 / D_M))
    assert tare.refused_wrench.force_x_n == pytest.approx(0.0, abs=1e-15)
    tare.step(np.full(4, 0.04), STRAIGHT)  # 0.49 N m: offsets this size are taken
    tare.step(np.full(4, 0.04), STRAIGHT)
    assert not tare.collecting and tare.refusals == 1


def test_torques_that_move_during_the_tare_are_refused():
    # A hand that lets go in the middle of the window, or a robot still settling after it did:
    # the first half's mean is 0.03 N m above the second's on wheel 2.
    tare = robot_tare(samples=4)
    tare.start()
    for reading in ([0.0, 0.0, 0.03, 0.0], [0.0, 0.0, 0.03, 0.0], np.zeros(4), np.zeros(4)):
        tare.step(np.array(reading), STRAIGHT)
    assert tare.refusals == 1 and tare.refused_wrench is None
    assert tare.refusal == (
        'a DEA torque moved by 0.030 N m during it (offsets stay within 0.02 N m)'
    )
    # Noise is no movement: +-0.01 alternating has the same mean in both halves.
    for k in range(4):
        tare.step(np.full(4, 0.01 * (-1) ** k), STRAIGHT)
    assert not tare.collecting and tare.refusals == 1


def test_a_handle_switch_showing_a_hand_starts_the_tare_again():
    tare = robot_tare(samples=3)
    tare.start()
    tare.step(np.zeros(4), STRAIGHT)
    tare.step(np.zeros(4), STRAIGHT, contact=True)
    tare.step(np.zeros(4), STRAIGHT, contact=True)  # the same hand: no second refusal
    assert tare.refusals == 1 and tare.refusal == 'the handle switch shows a hand'
    tare.step(np.zeros(4), STRAIGHT)
    tare.step(np.zeros(4), STRAIGHT, contact=True)  # back, after a free sample: a new one
    assert tare.refusals == 2
    for _ in range(2):
        tare.step(np.full(4, 0.02), STRAIGHT)
    assert tare.collecting  # only two free samples since the hand
    tare.step(np.full(4, 0.02), STRAIGHT)
    assert not tare.collecting
    np.testing.assert_allclose(tare.offset_nm, np.full(4, 0.02))


def test_no_samples_means_no_tare():
    tare = robot_tare(samples=0)
    tare.start()
    assert not tare.collecting
    np.testing.assert_array_equal(tare.step(np.full(4, 0.1), STRAIGHT), np.full(4, 0.1))


def test_a_new_enable_measures_again_and_counts_its_own_refusals():
    tare = TorqueTare(1, TareBounds(limit_nm=1.0))
    tare.start()
    tare.step(np.full(4, 0.1), STRAIGHT)
    tare.start()
    tare.step(np.full(4, -0.2), STRAIGHT)
    assert tare.offset_nm == pytest.approx(np.full(4, -0.2))
    bounded = robot_tare(samples=1)
    bounded.start()
    bounded.step(push_torques(8.0), STRAIGHT)
    bounded.start()
    assert bounded.refusals == 0 and bounded.refusal == '' and bounded.refused_wrench is None


def test_a_block_tares_as_its_steps_do_refusals_included():
    rng = np.random.default_rng(5)
    # A hand for the first 7 samples (one refused window of 5), then the DEAs alone.
    torque = 0.01 + 0.002 * rng.normal(size=(16, 4))
    torque[:7] += push_torques(8.0)
    angles = 0.01 * rng.normal(size=(16, 4))
    one, block = robot_tare(samples=5), robot_tare(samples=5)
    one.start()
    block.start()
    expected = np.array([one.step(t, a) for t, a in zip(torque, angles, strict=True)])
    first, collecting_first = block.step_block(torque[:3], angles[:3])
    rest, collecting_rest = block.step_block(torque[3:], angles[3:])
    np.testing.assert_array_equal(np.concatenate([first, rest]), expected)
    # Refused at the 5th sample; 6-10 hold part of the hand (refused: it moved), 11-15 free.
    assert np.concatenate([collecting_first, collecting_rest]).tolist() == [True] * 15 + [False]
    assert block.refusals == one.refusals == 2
    np.testing.assert_array_equal(block.offset_nm, one.offset_nm)
