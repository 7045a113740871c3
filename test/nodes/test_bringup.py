"""End to end: a recorded CAN log into bringup gives the frames the offline replay predicts.

The ICR_COMMAND frames on the bus must equal the offline replay of the same log after the CAN
quantisation. In-process on the virtual bus; on vcan0 the real command line
(`python3 -m azimut_force_guide bringup --ros-args ...`) runs as its own process.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.nodes.bringup import make_nodes
from azimut_force_guide.protocol.codec import AzimutCodec
from azimut_force_guide.protocol.messages import IcrCommand
from azimut_force_guide.replay import replay_log
from test.can_tiers import TIERS, TIME_SCALE, Monitor, Player, make_tier, wait_for
from test.support import FIXTURES, log_messages

CODEC = AzimutCodec()
LOG = 'push_forward.log'
# The bridge keeps only the newest command (keep-last 1: an older one is worthless to the
# robot). This VM stalls whole processes for 50 ms and more (a plain sleep loop shows it),
# which at 100 Hz bursts commands and supersedes some (seen at 3x); in 8x slow motion a stall
# fits in a period and on the host every command arrives.
SCALE = max(TIME_SCALE, 8.0)
WAIT = SCALE / TIME_SCALE  # wait_for() scales by TIME_SCALE; this makes it SCALE


def scaled_parameters() -> dict:
    """Rates and timeouts stretched by TIME_SCALE, identically for nodes and offline replay."""
    return {
        'rate_hz': 100.0 / SCALE,
        'command_rate_hz': 100.0 / SCALE,
        'command_timeout_s': 0.1 * SCALE,
        'input_timeout_s': 0.1 * SCALE,
        'auto_enable': True,
    }


def expected_frames() -> list[IcrCommand]:
    """What the robot must receive: the offline replay, quantised through the DBC."""
    params = PipelineParams(rate_hz=scaled_parameters()['rate_hz'])
    expected = []
    for row in replay_log(FIXTURES / LOG, params, CODEC):
        r = row.result
        command = IcrCommand(
            r.icr_x, r.icr_z, r.velocity_ratio, 1, r.velocity_ratio != 0.0, row.sample.counter
        )
        expected.append(CODEC.decode(*CODEC.encode(command)))
    return expected


def commands_per_sample(observed: list[IcrCommand], first_counter: int) -> list[IcrCommand]:
    """The first frame of each run of one sample_counter (later ones are repeats: stops)."""
    runs = []
    for command in observed:
        if not runs or runs[-1].sample_counter != command.sample_counter:
            runs.append(command)
    while runs and runs[0].sample_counter != first_counter:
        runs.pop(0)  # the bridge's stops before the first sample
    return runs


def send_log(bus) -> None:
    messages = [m for m in log_messages(LOG, SCALE) if m.arbitration_id != 0x100]
    player = Player(bus, messages)
    player.start()
    player.join()


@pytest.fixture(params=TIERS)
def tier(request, ros):
    return make_tier(request.param)


def run_in_process(tier, monitor) -> None:
    overrides = [Parameter(k, value=v) for k, v in scaled_parameters().items()]
    overrides += [
        Parameter('can_bus_type', value=tier.bus_type),
        Parameter('can_interface', value=tier.channel),
    ]
    nodes = make_nodes(
        bus_factory=tier.bridge_factory(CODEC.frame_ids), parameter_overrides=overrides
    )
    executor = SingleThreadedExecutor()
    for node in nodes:
        executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    player_bus = tier.bus()
    try:
        assert wait_for(lambda: nodes[0]._link.up, 10.0)
        time.sleep(0.5 * SCALE)  # discovery between the two nodes
        send_log(player_bus)
        assert wait_for(lambda: nodes[0].logic.counts['commands_forwarded'] >= 300, 10.0 * WAIT), (
            nodes[0].logic.summary_counts()
        )
        # Once the log is over the samples stop: one stale-input fault, and only that.
        assert wait_for(lambda: nodes[1].guide.supervisor.fault_count == 1, 5.0 * WAIT)
        assert 'stale input' in nodes[1].guide.supervisor.fault_reason
    finally:
        for node in nodes:
            getattr(node, 'close', lambda: None)()
        executor.shutdown(timeout_sec=2.0)
        for node in nodes:
            node.destroy_node()
        player_bus.shutdown()


def run_as_process(tier, monitor, tmp_path) -> None:
    params = tmp_path / 'params.yaml'
    lines = ['/**:', '  ros__parameters:']
    lines += [
        f'    {k}: {str(v).lower() if isinstance(v, bool) else v}'
        for k, v in scaled_parameters().items()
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
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env={**os.environ, 'PYTHONUNBUFFERED': '1'},
    )
    player_bus = tier.bus()
    try:
        # The bridge feeds the bus with stop commands as soon as it runs.
        assert wait_for(
            lambda: any(m.arbitration_id == 0x100 for m in list(monitor.frames)), 30.0
        ), 'bringup never came up'
        time.sleep(1.0 * SCALE)  # discovery between the two nodes
        send_log(player_bus)
        time.sleep(1.0 * SCALE)
    finally:
        process.send_signal(signal.SIGINT)
        output, _ = process.communicate(timeout=30 * SCALE)
        player_bus.shutdown()
    assert process.returncode == 0, output
    # Once the log is over the samples stop: one stale-input fault, and only that.
    faults = [line for line in output.splitlines() if 'FAULT' in line]
    assert len(faults) == 1 and 'stale input' in faults[0], output


def test_bringup_sends_what_the_offline_replay_predicts(tier, tmp_path):
    monitor = Monitor(tier.bus())
    monitor.start()
    try:
        if tier.name == 'virtual':
            run_in_process(tier, monitor)
        else:
            run_as_process(tier, monitor, tmp_path)
        time.sleep(0.2 * SCALE)
    finally:
        monitor.stop()
        monitor._bus.shutdown()
    observed = [c for _, c in monitor.commands(CODEC)]
    expected = expected_frames()
    got = commands_per_sample(observed, expected[0].sample_counter)
    # The guide sees every sample (its state evolves exactly as offline), but the bridge keeps
    # only the newest command, so on a slow machine a command can be superseded before it is
    # sent. Every command that reaches the bus must be exactly the offline one of its sample.
    position, matched, mismatches = 0, 0, []
    for command in got:
        while position < len(expected) and expected[position].sample_counter != (
            command.sample_counter
        ):
            position += 1
        if position == len(expected):
            break  # the stops after the log repeat the last counter: nothing left to match
        if command != expected[position]:
            mismatches.append((position, command, expected[position]))
        matched += 1
        position += 1
    assert not mismatches, mismatches[:3]
    assert len(expected) == 300 and matched >= 0.9 * len(expected), (matched, monitor.summary())
    assert any(e.enable and e.velocity_ratio != 0.0 for e in expected)  # it really moved
    # Stop on shutdown: the last frame on the bus is a stop.
    assert observed[-1].enable is False and observed[-1].velocity_ratio == 0.0
