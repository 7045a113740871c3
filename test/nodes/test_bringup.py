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
End to end: a (synthetic) CAN log into bringup gives the frames the offline replay predicts.

The ICR_COMMAND frames on the bus must equal the offline replay of the same log after the CAN
quantisation. In-process on the virtual bus, in lockstep with an injected clock: every sample is
answered, exactly, whatever the speed of the machine. On vcan0 the real command line
(`python3 -m azimut_force_guide bringup --ros-args ...`) runs as its own process, in real time:
there every command that reaches the bus must be the offline one of its sample, the last sample
is answered, and the stream ends with a stop.
"""

from __future__ import annotations

import signal
import sys
import threading

from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.nodes.bringup import make_nodes
from azimut_force_guide.protocol.codec import AzimutCodec
from azimut_force_guide.protocol.messages import IcrCommand
from azimut_force_guide.replay import replay_log
import can
from diagnostic_msgs.msg import DiagnosticArray
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from ..can_tiers import (
    make_tier,
    Monitor,
    play_in_lockstep,
    Player,
    RestampingBus,
    TIERS,
    TIME_SCALE,
    wait_until,
)
from ..processes import Watched
from ..support import FakeClock, FIXTURES, log_messages, stop_spinning, TIMING_CAUSES

CODEC = AzimutCodec()
LOG = 'push_forward.log'
# Real time (the process on vcan0): 8x slow motion at least, so that a stall of the machine
# (50 ms and more here) fits in a sample period; in the emulated guest TIME_SCALE is 8 already.
SCALE = max(TIME_SCALE, 8.0)


def real_time_parameters() -> dict:
    """Rates and timeouts stretched by SCALE, identically for the process and the replay."""
    return {
        'rate_hz': 100.0 / SCALE,
        'command_rate_hz': 100.0 / SCALE,
        'command_timeout_s': 0.05 * SCALE,
        'input_timeout_s': 0.1 * SCALE,
        'auto_enable': True,
        # Slowed down, the log's wheels roll SCALE times slower than their recorded speeds say:
        # the wheel-speed check would hold that robot (its widest tolerance lets it pass).
        'wheel_speed_tolerance_m_s': 2.0,
        # And their steer rates are SCALE times faster than their angles move now.
        'steer_rate_tolerance_rad_s': 10.0,
        # And their ROBOT_STATUS frames come SCALE times less often.
        'robot_status_timeout_s': 0.35 * SCALE,
    }


def expected_frames(rate_hz: float) -> list[IcrCommand]:
    """Compute what the robot must receive: the offline replay, quantised through the DBC."""
    expected = []
    for row in replay_log(FIXTURES / LOG, PipelineParams(rate_hz=rate_hz), CODEC):
        r = row.result
        command = IcrCommand(
            r.icr_x, r.icr_z, r.velocity_ratio, 1, r.velocity_ratio != 0.0, row.sample.counter
        )
        expected.append(CODEC.decode(*CODEC.encode(command)))
    return expected


def answers(observed: list[IcrCommand], expected: list[IcrCommand]) -> dict[int, IcrCommand]:
    """
    Find the command that answered each sample of the log, by the sample's index in it.

    Commands come in sample order; the bridge's own stop commands repeat the counter of the
    last command it forwarded, so only the first frame of a run of one counter answers a
    sample. The 8-bit counter wraps within the log: each run is matched to the next sample
    with its counter. The bridge's stops before the first command repeat counter 0, which is a
    sample of the log too: matching starts at the first run naming one of the log's first ten
    samples.
    """
    first = {e.sample_counter for e in expected[:10]}
    start = next((k for k, c in enumerate(observed) if c.sample_counter in first), len(observed))
    found: dict[int, IcrCommand] = {}
    position, last_counter = 0, None
    for command in observed[start:]:
        if command.sample_counter == last_counter:
            continue
        last_counter = command.sample_counter
        for k in range(position, len(expected)):
            if expected[k].sample_counter == command.sample_counter:
                found[k] = command
                position = k + 1
                break
    return found


@pytest.fixture(params=TIERS)
def tier(request, ros):
    return make_tier(request.param)


def run_in_process(tier, monitor) -> None:
    clock = FakeClock()
    overrides = [
        Parameter('auto_enable', value=True),
        Parameter('can_bus_type', value=tier.bus_type),
        Parameter('can_interface', value=tier.channel),
    ]
    factory = tier.bridge_factory(CODEC.frame_ids)
    nodes = make_nodes(
        bus_factory=lambda: RestampingBus(factory(), clock),
        clock=clock,
        parameter_overrides=overrides,
    )
    bridge, guide = nodes
    probe = rclpy.create_node('probe_bringup_diagnostics')
    arrays = []
    probe.create_subscription(DiagnosticArray, '/diagnostics', arrays.append, 10)
    executor = SingleThreadedExecutor()
    for node in (*nodes, probe):
        executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    player_bus = tier.bus()
    try:
        wait_until(lambda: bridge.bus_up, 'the bridge opening the bus')
        # Nothing wakes the executor while the bus thread runs (a wake-up holds the GIL for
        # about a millisecond): no timer of either node is armed; the ticks of the bus thread
        # check the input and publish both nodes' /diagnostics.
        assert all(timer.is_canceled() for node in nodes for timer in node.timers)
        # No DDS in the control loop: neither node subscribes to the other's topics.
        subscribed = {
            topic
            for node in nodes
            for topic, _ in node.get_subscriber_names_and_types_by_node(node.get_name(), '/')
        }
        assert not subscribed & {'/icr_command', '/joint_states', '/estop', '/robot_fault'}
        messages = [m for m in log_messages(LOG) if m.arbitration_id != 0x100]
        play_in_lockstep(player_bus, messages, monitor, clock)
        # Once the log is over the samples stop: one stale-input fault, and only that.
        clock.advance(0.2)
        wait_until(lambda: guide.guide.supervisor.fault_count > 0, 'the stale-input fault')
        assert guide.guide.supervisor.fault_count == 1
        assert 'stale input' in guide.guide.supervisor.fault_reason

        def reporting():
            names = {status.name for array in arrays for status in array.status}
            return {n.split(':')[0] for n in names} >= {bridge.get_name(), guide.get_name()}

        wait_until(reporting, 'both nodes in /diagnostics')
    finally:
        for node in nodes:
            getattr(node, 'close', lambda: None)()
        stop_spinning(executor, spinner)
        for node in (*nodes, probe):
            node.destroy_node()
        player_bus.shutdown()


class _DyingDriver:
    """A bus whose driver, once told, raises what no bus should (a bug): the bus thread dies."""

    def __init__(self, inner: can.BusABC) -> None:
        self._inner = inner
        self.broken = threading.Event()
        self.raised = threading.Event()  # the bus thread will not tick again

    def recv(self, timeout=None):
        if self.broken.is_set():
            self.raised.set()
            raise RuntimeError('driver bug')
        return self._inner.recv(timeout)

    def __getattr__(self, name: str):
        return getattr(self._inner, name)


@pytest.mark.parametrize('stop', ['a driver bug', 'a lifecycle cleanup'])
def test_when_the_bus_thread_stops_the_guide_faults_on_the_silence_by_itself(ros, stop):
    # The guide's stale check rides on the bus thread's ticks; once the thread has stopped
    # (died, or the bridge cleaned up) the guide's own timer must find the silence.
    tier, clock = make_tier('virtual'), FakeClock()
    factory = tier.bridge_factory(CODEC.frame_ids)
    drivers = []

    def bus_factory():
        drivers.append(_DyingDriver(RestampingBus(factory(), clock)))
        return drivers[-1]

    nodes = make_nodes(
        bus_factory=bus_factory,
        clock=clock,
        parameter_overrides=[Parameter('auto_enable', value=True)],
    )
    bridge, guide = nodes
    executor = SingleThreadedExecutor()
    for node in nodes:
        executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    player_bus, monitor = tier.bus(), Monitor(tier.bus())
    monitor.start()
    try:
        wait_until(lambda: bridge.bus_up, 'the bridge opening the bus')
        messages = [m for m in log_messages(LOG) if m.arbitration_id != 0x100]
        play_in_lockstep(player_bus, messages[:200], monitor, clock)
        assert guide.guide.supervisor.fault_count == 0
        if stop == 'a driver bug':
            drivers[-1].broken.set()
            wait_until(drivers[-1].raised.is_set, 'the bus thread dying')
        else:
            bridge.trigger_deactivate()
            bridge.trigger_cleanup()  # returns once the bus thread has stopped
            assert bridge.lifecycle_state == 'unconfigured'
        clock.advance(1.0)
        wait_until(lambda: guide.guide.supervisor.fault_count == 1, 'the stale-input fault')
        assert 'stale input' in guide.guide.supervisor.fault_reason
    finally:
        monitor.stop()
        monitor._bus.shutdown()
        for node in nodes:
            getattr(node, 'close', lambda: None)()
        stop_spinning(executor, spinner)
        for node in nodes:
            node.destroy_node()
        player_bus.shutdown()


def run_as_process(tier, monitor, tmp_path) -> list[str]:
    params = tmp_path / 'params.yaml'
    lines = ['/**:', '  ros__parameters:']
    lines += [
        f'    {k}: {str(v).lower() if isinstance(v, bool) else v}'
        for k, v in real_time_parameters().items()
    ]
    params.write_text('\n'.join(lines) + '\n')
    command = [
        sys.executable,
        '-m',
        'azimut_force_guide',
        'bringup',
        '--ros-args',
        '-p',
        f'can_interface:={tier.channel}',
        '--params-file',
        str(params),
    ]
    bringup = Watched(command)
    player_bus = tier.bus()
    try:
        wait_until(lambda: bringup.said('force guide enabled'), 'bringup to start')
        # The bridge feeds the bus with stop commands as soon as it runs.
        wait_until(
            lambda: any(m.arbitration_id == 0x100 for m in list(monitor.frames)),
            'the first stop command of the bridge',
        )
        messages = [m for m in log_messages(LOG, SCALE) if m.arbitration_id != 0x100]
        player = Player(player_bus, messages)
        player.start()
        player.join()
        # The process has worked off every sample when its input goes stale.
        wait_until(lambda: bringup.said('FAULT'), 'the stale-input fault after the log')
    finally:
        status = bringup.stop(signal.SIGINT, timeout_s=60 * SCALE)
        player_bus.shutdown()
    text = bringup.text
    assert status == 0, text
    assert 'Traceback' not in text and 'FATAL' not in text, text
    return [line for line in bringup.printed if 'FAULT' in line or 'stop' in line]


def test_bringup_sends_what_the_offline_replay_predicts(tier, tmp_path):
    monitor = Monitor(tier.bus())
    monitor.start()
    try:
        faults = []
        if tier.name == 'virtual':
            run_in_process(tier, monitor)
            expected = expected_frames(100.0)
        else:
            faults = run_as_process(tier, monitor, tmp_path)
            expected = expected_frames(real_time_parameters()['rate_hz'])
        # The last frame is the bridge's final stop on shutdown: wait until it is seen.
        wait_until(
            lambda: (
                any(m.arbitration_id == 0x100 for m in monitor.frames[-3:])
                and not monitor.commands(CODEC)[-1][1].enable
            ),
            'the final stop command',
        )
    finally:
        monitor.stop()
        monitor._bus.shutdown()
    observed = [c for _, c in monitor.commands(CODEC)]
    got = answers(observed, expected)
    assert len(expected) == 300
    assert any(e.enable and e.velocity_ratio != 0.0 for e in expected)  # it really moved
    mismatches = [(k, c, expected[k]) for k, c in sorted(got.items()) if c != expected[k]]
    if tier.name == 'virtual':
        # Lockstep: every sample is answered, each as the replay says.
        assert not mismatches, mismatches[:3]
        assert sorted(got) == list(range(300))
    elif not mismatches:
        # Real time: the bridge keeps only the newest command, so on a slow machine one can
        # be superseded before it goes out; the last sample's command never is. The samples
        # stop after the log: one stale-input fault, and only that.
        assert 299 in got, sorted(got)[-5:]
        guide_faults = [line for line in faults if 'FAULT' in line]
        assert len(guide_faults) == 1 and 'stale input' in guide_faults[0], faults
    else:
        # A starved guest (the emulated machine under load) may stall past a timing check:
        # what comes out is then still either the replay's command for its sample or a stop,
        # and the log says which timing check stopped the robot.
        assert all(not c.enable and c.velocity_ratio == 0.0 for _, c, _ in mismatches)
        assert any(cause in line for line in faults for cause in TIMING_CAUSES), faults
    # Stop on shutdown: the last frame on the bus is a stop.
    assert observed[-1].enable is False and observed[-1].velocity_ratio == 0.0
