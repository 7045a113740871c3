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

"""Closed loop without ROS: simulated robot and user, the force guide, real CAN frames."""

from pathlib import Path

from azimut_force_guide.closed_loop import run_closed_loop
from azimut_force_guide.parameters import robot_pipeline_params
from azimut_force_guide.protocol.messages import FaultCode, RobotState
from azimut_force_guide.sim.physics import PhysicsParams
from azimut_force_guide.sim.user import load_course, UserParams
import numpy as np
import pytest

COURSES = Path(__file__).resolve().parents[1] / 'config' / 'courses'
# No friction and two LSB of sensor noise: a noiseless DEA would read bit-for-bit constant
# torques, which the guide rightly takes for a stuck sensor.
QUIET = PhysicsParams(torque_noise_nm=0.002, dea_friction_nm=0.0)


class ConstantPush:
    """Pushes straight ahead with a constant force for a while, then lets go."""

    def __init__(self, force_n, until_s=None, step_s=0.01):
        self.force_n, self.until_s, self.step_s, self.t_s, self.done = (
            force_n,
            until_s,
            step_s,
            0.0,
            False,
        )

    def wrench(self, pose, velocity):
        self.t_s += self.step_s
        if self.until_s is not None and self.t_s > self.until_s:
            return np.zeros(2), 0.0
        return np.array([self.force_n, 0.0]), 0.0


ROBOT = robot_pipeline_params()  # config/azimut3.yaml's


def test_steady_push_settles_at_the_speed_the_admittance_predicts():
    course = load_course(COURSES / 'straight_4m.yaml')
    # Virtual mass 30 kg (+ nothing: the compensation takes the empty robot's 35 kg out) over
    # 30 N s/m: a 1 s time constant; 15 s settles it. The user starts after the tare.
    log, _, _ = run_closed_loop(
        course,
        params=ROBOT,
        max_time_s=15.0,
        physics=QUIET,
        pusher=ConstantPush(8.0),
        user_start_s=0.5,
    )
    data = log.arrays()
    # Each wheel's DEA sees d F / 4; the dead band takes 0.01 N m off each, the Butterworth's
    # DC gain is 1, the damping 30 N s/m turns the rest into speed.
    force_seen = 8.0 - 4 * ROBOT.torque_deadband_nm / 0.0875
    commanded = data['command_twist'][-200:, 0]
    assert np.mean(data['estimated'][-200:, 0]) == pytest.approx(force_seen, rel=0.02)
    assert np.mean(commanded) == pytest.approx(force_seen / 30.0, rel=0.02)
    # Each wheel module's own PI loop holds its commanded speed: no lead, no lag at rest.
    settled = data['velocity'][-200:, 0]
    assert np.mean(settled) == pytest.approx(np.mean(commanded), rel=0.01)
    assert np.std(settled) < 0.002


def test_the_paper_pipeline_oscillates_on_plain_wheel_loops():
    # Issue 12: the DEAs sense F_user - M a; through the Chebyshev's delay and a 10 kg virtual
    # mass on a 35 kg robot the loop is unstable (3-4 Hz). The robot configuration is not.
    course = load_course(COURSES / 'straight_4m.yaml')
    swings = {}
    for name, params in (('paper', None), ('robot', ROBOT)):
        log, _, _ = run_closed_loop(
            course, params=params, max_time_s=8.0, pusher=ConstantPush(8.0), user_start_s=0.5
        )
        estimate = log.arrays()['estimated'][300:, 0]
        swings[name] = float(np.ptp(estimate))
    assert swings['paper'] > 50.0
    assert swings['robot'] < 5.0


def test_hands_off_the_robot_configuration_stops_within_a_second():
    course = load_course(COURSES / 'straight_4m.yaml')
    log, _, _ = run_closed_loop(
        course,
        params=ROBOT,
        max_time_s=14.0,
        user=UserParams(cruise_speed_m_s=0.18, release_at_s=8.0),
        user_start_s=0.5,
        stop_at_goal=False,
    )
    data = log.arrays()
    t, speed = data['t_s'], np.abs(data['velocity'][:, 0])
    released = t >= 8.5
    assert speed[released][0] > 0.1
    assert np.all(speed[t >= 9.5] < 0.01)
    assert np.any(np.asarray(log.hands_off_detected)[t >= 9.0])


class PushAtEnable:
    """Pushes 8 N straight ahead through the enable's tare (0-2 s), and again at 4-7 s."""

    def __init__(self, step_s=0.01):
        self.t_s, self.step_s, self.done = 0.0, step_s, False

    def wrench(self, pose, velocity):
        self.t_s += self.step_s
        pushing = self.t_s < 2.0 or 4.0 <= self.t_s < 7.0
        return np.array([8.0 if pushing else 0.0, 0.0]), 0.0


@pytest.mark.parametrize('dea_lag_s', [0.03, 0.1])
def test_a_push_at_enable_is_not_tared_away(dea_lag_s):
    # Clipped into the tare (0.15 N m a wheel, before), the push came back as a 6.4 N pull
    # once released: the robot drove itself backwards at 0.2 m/s, 1.1 m in 8 s.
    course = load_course(COURSES / 'straight_4m.yaml')
    log, _, _ = run_closed_loop(
        course,
        params=ROBOT,
        max_time_s=10.0,
        pusher=PushAtEnable(),
        physics=PhysicsParams(dea_time_constant_s=dea_lag_s),
        stop_at_goal=False,
    )
    data = log.arrays()
    t, pose = data['t_s'], data['pose']
    heading = np.array([np.cos(pose[0, 2]), np.sin(pose[0, 2])])
    ahead = (pose[:, :2] - pose[0, :2]) @ heading
    speed = np.hypot(data['velocity'][:, 0], data['velocity'][:, 1])
    assert np.all(ahead > -0.001)  # never backwards
    assert np.all(np.abs(ahead[t < 4.0]) < 0.002)  # the tare refused the push: still
    assert ahead[t >= 7.0][0] > 0.3  # the second push moves it as a push from rest does
    assert np.all(speed[t >= 9.0] < 0.01)  # and it stops when let go


def test_a_handle_switch_reaches_the_guide():
    course = load_course(COURSES / 'straight_4m.yaml')
    log, _, _ = run_closed_loop(
        course,
        params=ROBOT,
        max_time_s=10.0,
        user=UserParams(cruise_speed_m_s=0.18, release_at_s=6.0),
        user_start_s=0.5,
        stop_at_goal=False,
        handle_switch=True,
    )
    flags = np.asarray(log.hands_off_detected)
    hands = np.asarray(log.hands_on)
    # The switch decides: hands-off exactly while the hands are off (once the tare is done).
    data = log.arrays()
    t = data['t_s']
    settled = t > 0.3
    np.testing.assert_array_equal(flags[settled], ~hands[settled])
    # No hand before the user starts: the enable's tare needs a free handle, and got one.
    assert not np.any(hands[t <= 0.5]) and np.all(hands[(t > 0.6) & (t < 6.0)])
    assert np.max(data['velocity'][:, 0]) > 0.1


@pytest.mark.parametrize('name', ['paper_fig12', 's_bend'])
def test_the_user_follows_a_winding_course_to_its_end(name):
    course = load_course(COURSES / f'{name}.yaml')
    _, summary, _ = run_closed_loop(course, params=ROBOT, max_time_s=60.0, user_start_s=0.5)
    assert summary.reached_goal
    assert summary.max_course_error_m < 1.0
    assert 0.1 < summary.mean_speed_m_s < 0.5


def test_the_user_reaches_the_end_of_a_straight_course():
    course = load_course(COURSES / 'straight_4m.yaml')
    _, summary, _ = run_closed_loop(course, params=ROBOT, max_time_s=60.0, user_start_s=0.5)
    assert summary.reached_goal
    assert summary.max_course_error_m < 0.2
    assert 0.1 < summary.mean_speed_m_s < 0.5
    assert summary.peak_push_n < 40.0


def test_estimate_follows_ground_truth_within_stated_error_and_delay():
    course = load_course(COURSES / 'straight_4m.yaml')
    log, _, _ = run_closed_loop(course, params=ROBOT, max_time_s=30.0, seed=3, user_start_s=0.5)
    data = log.arrays()
    truth, estimate = data['applied'][:, 0], data['estimated'][:, 0]
    pushing = truth > 1.0
    # Best alignment by cross-correlation: the filter and the DEA's elasticity delay it.
    lags = range(0, 40)
    errors = [
        np.sqrt(
            np.mean(
                (estimate[k:][pushing[: -k or None]] - truth[: -k or None][pushing[: -k or None]])
                ** 2
            )
        )
        for k in lags
    ]
    best = int(np.argmin(errors))
    # The DEA's elasticity (30 ms) and the Butterworth's group delay (about 20 ms); the
    # inertia compensation keeps the chassis' acceleration out of the estimate, which the
    # paper's pipeline carries (0.3-0.4 s of apparent delay on this simulator).
    assert 0.0 <= best / 100.0 <= 0.08
    # The dead band takes 0.46 N off the push; beyond that the estimate is within 2 N RMS.
    assert errors[best] < 4 * ROBOT.torque_deadband_nm / 0.0875 + 2.0


def test_firmware_watchdog_stops_the_robot_when_commands_stop():
    course = load_course(COURSES / 'straight_4m.yaml')

    def drop_after_3_s(t_s, frame):
        return frame if t_s < 3.0 else None

    log, _, robot = run_closed_loop(
        course,
        params=ROBOT,
        max_time_s=5.0,
        physics=QUIET,
        pusher=ConstantPush(8.0),
        command_hook=drop_after_3_s,
        user_start_s=0.5,
    )
    data = log.arrays()
    assert data['velocity'][280, 0] > 0.15  # moving before
    assert robot.firmware.state is RobotState.FAULT
    assert robot.firmware.fault_code is FaultCode.COMMAND_TIMEOUT
    assert np.all(robot.physics.speed_target == 0.0) and not robot.physics.drive_enabled
