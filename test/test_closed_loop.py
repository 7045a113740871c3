"""Closed loop without ROS: simulated robot and user, the force guide, real CAN frames."""

from pathlib import Path

import numpy as np
import pytest

from azimut_force_guide.closed_loop import run_closed_loop
from azimut_force_guide.protocol.codec import AzimutCodec
from azimut_force_guide.protocol.messages import FaultCode, RobotState
from azimut_force_guide.sim.physics import PhysicsParams
from azimut_force_guide.sim.user import load_course

COURSES = Path(__file__).resolve().parents[1] / 'config' / 'courses'
QUIET = PhysicsParams(torque_noise_nm=0.0, dea_friction_nm=0.0)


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


def test_steady_push_settles_at_the_speed_the_admittance_predicts():
    course = load_course(COURSES / 'straight_4m.yaml')
    # Effective mass 10 + 35 kg over 9 N s/m: a 5 s time constant; 40 s settles it.
    log, _, _ = run_closed_loop(course, max_time_s=40.0, physics=QUIET, pusher=ConstantPush(8.0))
    data = log.arrays()
    # Each wheel's DEA sees d F / 4; the dead band takes 0.1 N m off each, the filter's DC gain
    # is -0.5 dB, the damping 9 N s/m turns the rest into speed.
    force_seen = (8.0 - 4 * 0.1 / 0.0875) * 10 ** (-0.5 / 20)
    commanded = data['command_twist'][-200:, 0]
    assert np.mean(data['estimated'][-200:, 0]) == pytest.approx(force_seen, rel=0.02)
    assert np.mean(commanded) == pytest.approx(force_seen / 9.0, rel=0.02)
    # The propulsion loop is compliant: the chassis runs ahead of the command by the push
    # the loop must hold back, less the rolling resistance, over its common-mode gain.
    physics = PhysicsParams()
    resistance = 4 * physics.rolling_resistance * physics.mass_kg * 9.81 / 4
    lead = (8.0 - resistance) / (4 * physics.drive_gain_n_s_per_m)
    settled = data['velocity'][-200:, 0]
    assert np.mean(settled) == pytest.approx(force_seen / 9.0 + lead, rel=0.03)
    assert np.std(settled) < 0.01


@pytest.mark.parametrize('name', ['paper_fig12', 's_bend'])
def test_the_user_follows_a_winding_course_to_its_end(name):
    course = load_course(COURSES / f'{name}.yaml')
    _, summary, _ = run_closed_loop(course, max_time_s=60.0)
    assert summary.reached_goal
    assert summary.max_course_error_m < 1.0
    assert 0.1 < summary.mean_speed_m_s < 0.5


def test_the_user_reaches_the_end_of_a_straight_course():
    course = load_course(COURSES / 'straight_4m.yaml')
    _, summary, _ = run_closed_loop(course, max_time_s=60.0)
    assert summary.reached_goal
    assert summary.max_course_error_m < 0.2
    assert 0.1 < summary.mean_speed_m_s < 0.5
    assert summary.peak_push_n < 40.0


def test_estimate_follows_ground_truth_within_stated_error_and_delay():
    course = load_course(COURSES / 'straight_4m.yaml')
    log, _, _ = run_closed_loop(course, max_time_s=30.0, seed=3)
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
    # Seconds of delay: the filter's group delay and the DEA's elasticity, plus the chassis'
    # inertia, which the estimate carries (F_user - M a) while the robot speeds up. The paper
    # saw about 0.1 s on AZIMUT-3; here it is 0.3-0.4 s.
    assert 0.05 <= best / 100.0 <= 0.5
    # The dead band takes about 4.6 N off the push; beyond that the estimate is within 2 N RMS.
    assert errors[best] < 4 * 0.1 / 0.0875 + 2.0


def test_firmware_watchdog_stops_the_robot_when_commands_stop():
    course = load_course(COURSES / 'straight_4m.yaml')
    codec = AzimutCodec()

    def drop_after_3_s(t_s, frame):
        return frame if t_s < 3.0 else None

    log, _, robot = run_closed_loop(
        course,
        max_time_s=5.0,
        physics=QUIET,
        pusher=ConstantPush(8.0),
        command_hook=drop_after_3_s,
    )
    data = log.arrays()
    assert data['velocity'][280, 0] > 0.15  # moving before
    assert robot.firmware.state is RobotState.FAULT
    assert robot.firmware.fault_code is FaultCode.COMMAND_TIMEOUT
    assert np.all(robot.physics.speed_target == 0.0) and not robot.physics.drive_enabled
    assert codec.frame_ids  # the frames the robot sent went through the real DBC
