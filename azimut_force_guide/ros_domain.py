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

"""
A DDS domain of its own for a test session or a benchmark: never the robot's graph.

On the robot's PC the tests' and benchmarks' nodes are called force_guide and can_bridge,
like the live ones, and they publish joint_states, call ~/enable and set parameters. On the
robot's domain they would reach the live nodes (and the live nodes them: a test then fails on
samples it never sent). Each process that runs them takes a domain that is free: not the one
the shell names (a robot's), none a DDS participant in this network namespace has a port of
(the RTPS well-known ports, 7400 + 250 per domain: live nodes started from another shell, any
user's), and none that another run of the same user holds (a lock file per domain, held while
the process lives: a test session's contexts come and go, and between two of them its domain
has no port open). The search starts from the process id, so that two runs rarely try the same
domain first.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, MutableMapping
import fcntl
import os
from pathlib import Path
import stat

__all__ = [
    'another_private_domain',
    'check_demo_domain',
    'claim_domain',
    'DEMO_DOMAIN_ID',
    'domains_with_ports',
    'LOCK_FOLDER',
    'private_domain_id',
    'release_demo_domain',
    'use_private_domain',
]

DEMO_DOMAIN_ID = 97  # the demo's nodes (python3 -m azimut_force_guide demo)
# Linux: domains 0-101 (the ROS 2 docs' advice: their ports stay below the ephemeral range, but
# for 101's last 132, where an outgoing socket of anything may mark 101 busy: harmless).
_HIGHEST_DOMAIN_ID = 101


# The RTPS well-known ports (DDS-RTPS 2.x, 9.6.1.1): 7400 + 250 x domain + a few offsets and
# two per participant, all within the domain's 250.
_PORT_BASE = 7400
_DOMAIN_GAIN = 250
_PROC_NET_UDP = ('/proc/net/udp', '/proc/net/udp6')


def _bound_udp_ports(tables: Iterable[str] = _PROC_NET_UDP) -> set[int]:
    # The local ports of the UDP sockets of this network namespace (every user's: the kernel
    # lists them all; a container's own namespace shows its own). No table (not Linux): nothing
    # known, nothing avoided.
    ports = set()
    for table in tables:
        try:
            with open(table, encoding='ascii') as handle:
                lines = handle.read().splitlines()[1:]
        except OSError:
            continue
        ports.update(_local_ports(lines))
    return ports


def _local_ports(lines: Iterable[str]) -> set[int]:
    # '  12: 00000000:1CE8 00000000:0000 07 ...': the local address's port, in hex.
    ports = set()
    for line in lines:
        fields = line.split()
        if len(fields) > 1 and ':' in fields[1]:
            try:
                ports.add(int(fields[1].rsplit(':', 1)[1], 16))
            except ValueError:
                continue
    return ports


def domains_with_ports(ports: Iterable[int]) -> set[int]:
    """Give the domains in 0..101 whose RTPS port range holds one of these UDP ports."""
    domains = set()
    for port in ports:
        domain, _ = divmod(port - _PORT_BASE, _DOMAIN_GAIN)
        if port >= _PORT_BASE and domain <= _HIGHEST_DOMAIN_ID:
            domains.add(domain)
    return domains


# The domains this process holds: fd of each lock file, open while the process lives.
_CLAIMS: dict[int | str, int] = {}  # by domain (a run's), or 'demo-N' (a demo's)


# One place for every run of a user, whatever its TMPDIR: runs with different ones must meet.
LOCK_FOLDER = Path('/tmp') / f'azimut_force_guide-{os.getuid()}-ros-domains'


def _own_folder(folder: Path) -> bool:
    # Made if missing; used only if it is a folder of this user's that nobody else may write:
    # another user's (or a symlink planted there) could hold every lock, or point them
    # elsewhere.
    folder.mkdir(mode=0o700, exist_ok=True)
    status = os.lstat(folder)
    return (
        stat.S_ISDIR(status.st_mode)
        and status.st_uid == os.getuid()
        and not status.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
    )


def claim_domain(domain: int, folder: Path = LOCK_FOLDER) -> bool:
    """
    Take a domain for this process's life (a lock file); False if another process holds it.

    A domain this process holds already is its own (True). Where no lock can be taken (no
    such folder can be made, one not this user's alone, a file system without locks), nothing
    is known of other runs, and the domain is taken: the port check still stands.

    Args:
        domain: The domain.
        folder: Where the lock files are (LOCK_FOLDER: one per user).

    """
    return _claim(domain, f'{domain}.lock', folder)


def _claim(key: int | str, file_name: str, folder: Path) -> bool:
    if key in _CLAIMS:
        return True
    try:
        if not _own_folder(folder):
            return True
        fd = os.open(folder / file_name, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o600)
    except OSError:
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)  # held by another run
        return False
    except OSError:
        os.close(fd)  # no locks here (ENOLCK: a network file system without them)
        return True
    _CLAIMS[key] = fd
    return True


def release_demo_domain(domain: int) -> None:
    """Let another demo have the domain check_demo_domain took (the demo ended)."""
    fd = _CLAIMS.pop(f'demo-{domain}', None)
    if fd is not None:
        os.close(fd)  # the lock goes with it


def check_demo_domain(domain: int, folder: Path = LOCK_FOLDER) -> bool:
    """
    Take a domain for a demo (until release_demo_domain), or say why it cannot be the demo's.

    Not 0, ROS's default, where a robot's nodes run; within 1..101 (beyond, its ports reach
    the ephemeral range); and no other demo of this user's on it (a lock of the demo's own,
    apart from the test runs' locks: a test's demo runs on a domain its session holds).
    Observers on the domain (``ros2 topic echo``, a bag recording) are not a reason: they
    are how a demo is watched.

    Returns:
        Whether a lock was taken (none where none can be: see claim_domain): release it.

    Raises:
        ValueError: Naming why, and what to pass instead.

    """
    if not 1 <= domain <= _HIGHEST_DOMAIN_ID:
        raise ValueError(
            f"DDS domain {domain}: choose one in 1..{_HIGHEST_DOMAIN_ID} (0 is ROS's default, "
            "a robot's graph; above 101 the domain's ports reach Linux's ephemeral range)"
        )
    key = f'demo-{domain}'
    if key in _CLAIMS or not _claim(key, f'{key}.lock', folder):
        raise ValueError(
            f'DDS domain {domain}: another demo of yours runs on it (their nodes would take '
            "each other's samples and commands): pass --domain-id with another"
        )
    return key in _CLAIMS


def private_domain_id(
    pid: int, avoid: Collection[int] = (), free: Callable[[int], bool] = lambda domain: True
) -> int:
    """
    Give a domain in 1..101 for process pid: not 0 (ROS's default), the demo's or any in avoid.

    Args:
        pid: The process id the search starts from.
        avoid: Domains that must not be chosen (the one inherited from the shell, the robot's).
        free: Asked of each candidate in turn (it may take it): the first it accepts is given.

    Raises:
        ValueError: No domain is left.

    """
    taken = {0, DEMO_DOMAIN_ID, *avoid}
    for step in range(_HIGHEST_DOMAIN_ID):
        domain = (pid + step) % _HIGHEST_DOMAIN_ID + 1
        if domain not in taken and free(domain):
            return domain
    raise ValueError(f'no free domain in 1..{_HIGHEST_DOMAIN_ID} outside {sorted(taken)}')


def _free_here(
    bound_ports: Callable[[], Iterable[int]], claim: Callable[[int], bool]
) -> Callable[[int], bool]:
    # A domain with no participant's port on this machine now, which we then hold.
    busy = domains_with_ports(bound_ports())
    return lambda domain: domain not in busy and claim(domain)


# Set beside ROS_DOMAIN_ID by use_private_domain: the processes a run starts keep its domain,
# and know the one the shell had set (a robot's), which they avoid too.
_MARK = 'AZIMUT_PRIVATE_DOMAIN_ID'
_SHELL_MARK = 'AZIMUT_SHELL_DOMAIN_ID'


def _shell_domain(environ: MutableMapping[str, str]) -> list[int]:
    shell = environ.get(_SHELL_MARK, '')
    return [int(shell)] if shell.isdigit() else []


def use_private_domain(
    environ: MutableMapping[str, str] = os.environ,
    pid: int | None = None,
    bound_ports: Callable[[], Iterable[int]] = _bound_udp_ports,
    claim: Callable[[int], bool] = claim_domain,
) -> int:
    """
    Set ROS_DOMAIN_ID to a free private domain (before rclpy starts); give it.

    The domain inherited from the shell (a robot's) is avoided, not reused. One that a parent
    process chose this way is kept: a benchmark's bridge process must meet its guide.

    Args:
        environ: The environment to set it in.
        pid: The process id the search starts from (this one's by default).
        bound_ports: The UDP ports bound on this machine now (read from the kernel).
        claim: Takes a domain for this process (False: another run holds it).

    """
    inherited = environ.get('ROS_DOMAIN_ID', '').strip()
    if inherited and environ.get(_MARK) == inherited:
        return int(inherited)
    environ[_SHELL_MARK] = inherited
    domain = private_domain_id(
        os.getpid() if pid is None else pid,
        _shell_domain(environ),
        _free_here(bound_ports, claim),
    )
    environ['ROS_DOMAIN_ID'] = environ[_MARK] = str(domain)
    return domain


def another_private_domain(
    offset: int,
    environ: MutableMapping[str, str] = os.environ,
    pid: int | None = None,
    bound_ports: Callable[[], Iterable[int]] = _bound_udp_ports,
    claim: Callable[[int], bool] = claim_domain,
) -> int:
    """
    Give another private domain, for processes a test starts apart from its session's nodes.

    Neither the session's (use_private_domain's, which must have run) nor the shell's, and free
    as use_private_domain's is.

    Args:
        offset: Sets the callers apart from each other.
        environ: The session's environment.
        pid: The process id the search starts from (this one's by default).
        bound_ports: As for use_private_domain.
        claim: As for use_private_domain.

    """
    avoid = [int(environ[_MARK]), *_shell_domain(environ)]
    return private_domain_id(
        (os.getpid() if pid is None else pid) + offset, avoid, _free_here(bound_ports, claim)
    )
