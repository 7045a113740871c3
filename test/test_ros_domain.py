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

import errno
import fcntl
import os
import socket

from azimut_force_guide import ros_domain
from azimut_force_guide.ros_domain import (
    another_private_domain,
    check_demo_domain,
    claim_domain,
    DEMO_DOMAIN_ID,
    domains_with_ports,
    private_domain_id,
    release_demo_domain,
    use_private_domain,
)
import pytest
import rclpy

# Nothing bound, every domain free: the choice alone (these tests claim nothing for real).
CHOICE_ALONE = {'bound_ports': lambda: (), 'claim': lambda domain: True}


def rtps_port(domain: int, offset: int = 0) -> int:
    """Give a port of the domain's RTPS range (7400 + 250 x domain + offset)."""
    return 7400 + 250 * domain + offset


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
    chosen = use_private_domain(robot, pid=4, **CHOICE_ALONE)  # pid 4 would give 5: the robot's
    assert chosen != 5 and robot['ROS_DOMAIN_ID'] == str(chosen)
    child = dict(robot)  # what a process it starts inherits
    assert use_private_domain(child, pid=50, **CHOICE_ALONE) == chosen
    other_run = {'ROS_DOMAIN_ID': str(chosen)}  # the same number from a shell: avoided
    assert use_private_domain(other_run, pid=50, **CHOICE_ALONE) != chosen


def test_another_domain_avoids_the_sessions_and_the_shells():
    environ = {'ROS_DOMAIN_ID': '5'}  # a robot's, exported in the shell
    session = use_private_domain(environ, pid=10, **CHOICE_ALONE)
    # pid 10 + offset 0 would give 11 (the session's), + offset -6 would give 5 (the robot's).
    assert another_private_domain(0, environ, pid=10, **CHOICE_ALONE) not in (session, 5)
    assert another_private_domain(-6, environ, pid=10, **CHOICE_ALONE) not in (session, 5)
    assert private_domain_id(4) == 5  # what -6 would have given without the shell's mark


def test_every_domain_taken_is_an_error():
    with pytest.raises(ValueError, match='no free domain'):
        private_domain_id(3, avoid=range(102))


def test_the_rtps_port_ranges_name_their_domains():
    ports = [rtps_port(3), rtps_port(3, 249), rtps_port(4), rtps_port(101, 249), 7399, 60000]
    assert domains_with_ports(ports) == {3, 4, 101}


def test_a_domain_with_a_participants_port_is_passed_over():
    # pid 4 starts the search at 5; a participant of domain 5 (its unicast port) and one of 6.
    environ = {}
    bound = [rtps_port(5, 11), rtps_port(6, 10)]
    free = {'bound_ports': lambda: bound, 'claim': lambda domain: True}
    assert use_private_domain(environ, pid=4, **free) == 7
    # From 5 again: 5 and 6 bound, 7 the session's.
    assert another_private_domain(0, environ, pid=4, **free) == 8


def test_a_domain_another_run_holds_is_passed_over():
    environ = {}
    chosen = use_private_domain(
        environ, pid=4, bound_ports=lambda: (), claim=lambda domain: domain not in (5, 6)
    )
    assert chosen == 7


def test_a_port_bound_on_this_machine_is_seen():
    # A real socket on the port a participant of a domain free now would have: read back from
    # the kernel's table (/proc/net/udp), that domain is passed over, and taken without it.
    busy = domains_with_ports(ros_domain._bound_udp_ports())
    first = next(d for d in range(1, 101) if d not in busy and d != DEMO_DOMAIN_ID)
    start = {'pid': first - 1, 'claim': lambda domain: True}  # the search starts at first
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        try:
            sock.bind(('127.0.0.1', rtps_port(first, 249)))
        except OSError:
            pytest.skip(f'the port of domain {first} is in use already')
        assert use_private_domain({}, **start) != first
    assert use_private_domain({}, **start) == first


def test_a_claimed_domain_is_held_until_the_process_ends(tmp_path, monkeypatch):
    monkeypatch.setattr(ros_domain, '_CLAIMS', {})
    assert claim_domain(7, tmp_path)
    assert claim_domain(7, tmp_path)  # ours already
    # Another run: a lock of its own on the domain's file (flock locks an open file, so a
    # second open one is another holder, as another process's would be).
    other = os.open(tmp_path / '8.lock', os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert not claim_domain(8, tmp_path)
        fd = os.open(tmp_path / '7.lock', os.O_RDWR)
        with pytest.raises(BlockingIOError):  # 7 really is held, by this process's claim
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.close(fd)
    finally:
        os.close(other)
    for fd in ros_domain._CLAIMS.values():
        os.close(fd)


def test_without_a_folder_for_the_locks_a_domain_is_still_taken(tmp_path, monkeypatch):
    monkeypatch.setattr(ros_domain, '_CLAIMS', {})
    blocker = tmp_path / 'a file'
    blocker.write_text('')
    assert claim_domain(9, blocker / 'locks')  # no folder can be made under a file


def test_a_lock_folder_others_may_write_is_not_trusted(tmp_path, monkeypatch):
    # Another user's folder (or one anybody may write) could hold every lock: the domain is
    # taken without one, as where no lock can be taken at all.
    monkeypatch.setattr(ros_domain, '_CLAIMS', {})
    shared = tmp_path / 'shared'
    shared.mkdir()
    shared.chmod(0o777)
    assert claim_domain(9, shared)
    assert list(shared.iterdir()) == [] and 9 not in ros_domain._CLAIMS


def test_a_file_system_without_locks_takes_the_domain(tmp_path, monkeypatch):
    monkeypatch.setattr(ros_domain, '_CLAIMS', {})

    def no_locks(fd, operation):
        raise OSError(errno.ENOLCK, 'No locks available')

    monkeypatch.setattr(ros_domain.fcntl, 'flock', no_locks)
    assert claim_domain(9, tmp_path) and 9 not in ros_domain._CLAIMS


def test_a_demos_domain_is_refused_while_another_demo_holds_it(tmp_path, monkeypatch):
    monkeypatch.setattr(ros_domain, '_CLAIMS', {})
    # A test run's claim of 12 (its demo runs there) is not another demo's.
    run = os.open(tmp_path / '12.lock', os.O_RDWR | os.O_CREAT)
    other = os.open(tmp_path / 'demo-13.lock', os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(run, fcntl.LOCK_EX | fcntl.LOCK_NB)
        fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert check_demo_domain(12, tmp_path)
        # A second demo of this process while the first runs: another demo too.
        with pytest.raises(ValueError, match='DDS domain 12: another demo of yours runs on it'):
            check_demo_domain(12, tmp_path)
        with pytest.raises(ValueError, match='DDS domain 13: another demo of yours runs on it'):
            check_demo_domain(13, tmp_path)
        # The demo ended: another may have the domain (a second open file locks it).
        release_demo_domain(12)
        after = os.open(tmp_path / 'demo-12.lock', os.O_RDWR)
        fcntl.flock(after, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.close(after)
    finally:
        os.close(run)
        os.close(other)
    assert ros_domain._CLAIMS == {}


@pytest.mark.parametrize('domain', [0, 102, -1])
def test_a_demos_domain_is_one_a_robot_does_not_use_and_linux_leaves_free(tmp_path, domain):
    with pytest.raises(ValueError, match=f'DDS domain {domain}: choose one in 1..101'):
        check_demo_domain(domain, tmp_path)
    assert list(tmp_path.iterdir()) == []
