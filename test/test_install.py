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
The package as the robot builds it: a non-editable ``colcon build`` in a scratch workspace.

The sources are copied into ``ws/src`` (an editable install or a symlinked source tree would
hide what the build leaves out), built, and then used only from the install tree: what lands
in share/ and site-packages, every executable ``ros2 run`` starts (each reaches its ready
state, exits 0 on SIGINT, and the bus ones send their last stop command), and ``colcon test``
running the ament linters. The executables talk over python-can's udp_multicast interface, a
virtual CAN bus across processes.
"""

import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import threading
import uuid

from azimut_force_guide.protocol.codec import AzimutCodec
import can
import pytest

from .can_tiers import wait_until
from .processes import Watched
from .support import another_private_domain, ROOT

PACKAGE = 'azimut_force_guide'
CODEC = AzimutCodec()
BIN = Path(sys.executable).parent


def sources() -> list[str]:
    """List the files of the package as committed (a clean clone), or the tree without outputs."""
    done = subprocess.run(
        ['git', 'ls-files'], cwd=ROOT, capture_output=True, text=True, check=False
    )
    if done.returncode == 0 and done.stdout.strip():
        return done.stdout.split()
    skip = {'.git', '.venv', 'build', 'install', 'log', 'out', '__pycache__'}
    return [
        str(path.relative_to(ROOT))
        for path in ROOT.rglob('*')
        if path.is_file() and not skip & set(path.relative_to(ROOT).parts)
    ]


def colcon(workspace: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, 'PATH': f'{BIN}{os.pathsep}{os.environ["PATH"]}'}
    return subprocess.run(
        [str(BIN / 'colcon'), *args],
        cwd=workspace,
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    workspace = tmp_path_factory.mktemp('ws')
    source = workspace / 'src' / PACKAGE
    for name in sources():
        target = source / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, target)
    done = colcon(workspace, 'build', '--event-handlers', 'console_direct-')
    assert done.returncode == 0, done.stdout + done.stderr
    return workspace


def installed(workspace: Path) -> Path:
    return workspace / 'install' / PACKAGE


def site_packages(workspace: Path) -> Path:
    found = list(installed(workspace).glob('lib/python3*/site-packages'))
    assert len(found) == 1, found
    return found[0]


def test_share_holds_the_manifest_the_configuration_and_the_launch_file(workspace):
    share = installed(workspace) / 'share' / PACKAGE
    expected = ['package.xml', 'config/azimut3.dbc', 'launch/force_guide.launch.py']
    expected += [str(p.relative_to(ROOT)) for p in (ROOT / 'config').rglob('*.yaml')]
    missing = [name for name in expected if not (share / name).is_file()]
    assert not missing, missing
    assert len(list((ROOT / 'config' / 'courses').glob('*.yaml'))) >= 3
    marker = installed(workspace) / 'share/ament_index/resource_index/packages' / PACKAGE
    assert marker.is_file()


def test_only_the_package_lands_in_site_packages_whole(workspace):
    site = site_packages(workspace)
    top = {p.name for p in site.iterdir()}
    assert {name for name in top if not name.endswith('.egg-info')} == {PACKAGE}
    # Every module of the source tree is installed, and its shipped data.
    modules = {str(p.relative_to(ROOT)) for p in (ROOT / PACKAGE).rglob('*.py')}
    installed_modules = {str(p.relative_to(site)) for p in (site / PACKAGE).rglob('*.py')}
    assert modules == installed_modules, modules ^ installed_modules
    for name in ('example_push.log', 'example_push.json'):
        assert (site / PACKAGE / 'data' / name).is_file()


def sourced(workspace: Path, command: list[str]) -> list[str]:
    """Wrap a command in the install tree's environment (as `source install/setup.sh`)."""
    quoted = ' '.join(f"'{part}'" for part in command)
    return ['bash', '-c', f'. "{workspace}/install/setup.sh" && exec {quoted}']


def test_the_installed_package_imports_from_the_install_tree(workspace, tmp_path):
    probe = (
        'import azimut_force_guide.nodes.bringup, azimut_force_guide.demo as demo; '
        'print(demo.__file__)'
    )
    done = subprocess.run(
        sourced(workspace, [sys.executable, '-c', probe]),
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert Path(done.stdout.strip()).is_relative_to(site_packages(workspace))


class Monitor(threading.Thread):
    def __init__(self, channel: str) -> None:
        super().__init__(daemon=True)
        self.bus = can.Bus(interface='udp_multicast', channel=channel)
        self.frames: list[can.Message] = []
        self.running = True

    def run(self) -> None:
        while self.running:
            message = self.bus.recv(0.05)
            if message is not None:
                self.frames.append(message)

    def commands(self, after: int = 0) -> list:
        return [
            CODEC.decode(m.arbitration_id, bytes(m.data))
            for m in self.frames[after:]
            if m.arbitration_id == 0x100
        ]

    def stop(self) -> None:
        self.running = False
        self.join(timeout=10)
        self.bus.shutdown()


# Executable -> (line that says it is ready, it sends stop commands on the bus).
EXECUTABLES = {
    'can_bridge': ('active: forwarding commands', True),
    'force_guide': ('force guide disabled', False),
    'bringup': ('active: forwarding commands', True),
    'simulator': ('simulated AZIMUT-3 on udp_multicast', False),
}


@pytest.mark.parametrize('executable', sorted(EXECUTABLES))
def test_each_executable_starts_and_stops_cleanly_on_sigint(workspace, executable):
    ready, sends_stops = EXECUTABLES[executable]
    group = f'239.74.{uuid.uuid4().int % 250 + 1}.{uuid.uuid4().int % 250 + 1}'
    monitor = Monitor(group)
    monitor.start()
    program = installed(workspace) / 'lib' / PACKAGE / executable
    command = [
        str(program),
        '--ros-args',
        '-p',
        'can_bus_type:=udp_multicast',
        '-p',
        f'can_interface:={group}',
    ]
    program = Watched(
        sourced(workspace, command), env={'ROS_DOMAIN_ID': another_private_domain(43)}
    )
    try:
        wait_until(
            lambda: program.said(ready) or not program.running(), f'{executable}: {ready}'
        )
        assert program.running(), program.text
        if sends_stops:
            wait_until(lambda: monitor.commands(), f'{executable}: a stop command on the bus')
        if executable == 'simulator':
            wait_until(lambda: len(monitor.frames) > 20, 'the simulated robot on the bus')
        mark = len(monitor.frames)
        status = program.stop(signal.SIGINT)
    finally:
        program.kill()
        monitor.stop()
    text = program.text
    assert status == 0, text
    assert 'Traceback' not in text and 'FATAL' not in text, text
    if sends_stops:
        last = monitor.commands(mark)
        assert last and not last[-1].enable and last[-1].velocity_ratio == 0.0


def test_colcon_test_runs_the_ament_linters(workspace):
    done = colcon(workspace, 'test', '--pytest-args', '-m', 'linter', '-p', 'no:cacheprovider')
    assert done.returncode == 0, done.stdout + done.stderr
    result = colcon(workspace, 'test-result', '--all', '--verbose')
    assert result.returncode == 0, result.stdout
    assert '3 tests, 0 errors, 0 failures, 0 skipped' in result.stdout, result.stdout
