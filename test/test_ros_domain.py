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

"""A test session's and a benchmark's nodes never share the robot's DDS domain."""

import os

from azimut_force_guide.ros_domain import (
    another_private_domain,
    DEMO_DOMAIN_ID,
    private_domain_id,
    use_private_domain,
)
import pytest
import rclpy


def test_this_session_is_off_the_robots_domain():
    # conftest chose it before any context started: a node made now is on it.
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        domain = context.get_domain_id()
    finally:
        context.try_shutdown()
    assert domain == int(os.environ['ROS_DOMAIN_ID'])
    assert domain not in (0, DEMO_DOMAIN_ID)


@pytest.mark.parametrize('pid', [0, 1, 96, 100, 101, 4_194_303])
def test_a_private_domain_is_never_0_the_demos_or_one_to_avoid(pid):
    domain = private_domain_id(pid, avoid=[(pid % 101) + 1])
    assert 1 <= domain <= 101
    assert domain not in (0, DEMO_DOMAIN_ID, (pid % 101) + 1)


def test_the_shells_domain_is_avoided_and_a_parents_choice_kept():
    robot = {'ROS_DOMAIN_ID': '5'}
    chosen = use_private_domain(robot, pid=4)  # pid 4 would give 5: the robot's
    assert chosen != 5 and robot['ROS_DOMAIN_ID'] == str(chosen)
    child = dict(robot)  # what a process it starts inherits
    assert use_private_domain(child, pid=50) == chosen
    other_run = {'ROS_DOMAIN_ID': str(chosen)}  # the same number from a shell: avoided
    assert use_private_domain(other_run, pid=50) != chosen


def test_another_domain_avoids_the_sessions_and_the_shells():
    environ = {'ROS_DOMAIN_ID': '5'}  # a robot's, exported in the shell
    session = use_private_domain(environ, pid=10)
    # pid 10 + offset 0 would give 11 (the session's), + offset -6 would give 5 (the robot's).
    assert another_private_domain(0, environ, pid=10) not in (session, 5)
    assert another_private_domain(-6, environ, pid=10) not in (session, 5)
    assert private_domain_id(4) == 5  # what -6 would have given without the shell's mark


def test_every_domain_taken_is_an_error():
    with pytest.raises(ValueError, match='no domain'):
        private_domain_id(3, avoid=range(102))
