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

"""The bridge's diagnostics, free of ROS: three statuses (CAN bus, robot, commands) as data."""

from __future__ import annotations

from dataclasses import dataclass

from azimut_force_guide.bridge.bridge import Bridge
from azimut_force_guide.bridge.error_frames import BusState
from azimut_force_guide.diagnostics import ERROR, key_values, OK, STALE, Status, WARN
from azimut_force_guide.protocol.messages import FaultCode, RobotState

__all__ = ['LinkInfo', 'bridge_statuses']


@dataclass(frozen=True)
class LinkInfo:
    """
    What the node knows of its bus link.

    Attributes:
        interface: Interface name (can0) or virtual channel.
        bus_type: python-can interface type.
        configured: The node has a link at all (a lifecycle node may not).
        up: The bus is open.
        last_error: Why it is not, if it is not.
        opened: How many times it was opened.
        receive_buffer_bytes: Socket receive buffer the kernel gave (None: no socket).
        receive_buffer_requested_bytes: What was asked for.
        rx_frames_per_s: Frames received per second since the last report.
        tx_frames_per_s: Frames sent per second since the last report.
        reader_failure: Why the receive thread died ('' while it runs).

    """

    interface: str
    bus_type: str
    configured: bool
    up: bool
    last_error: str
    opened: int
    receive_buffer_bytes: int | None
    receive_buffer_requested_bytes: int
    rx_frames_per_s: float
    tx_frames_per_s: float
    reader_failure: str = ''


def bus_status(node: str, bridge: Bridge, link: LinkInfo) -> Status:
    """Describe the CAN bus: state, traffic, everything odd counted by reason."""
    name = f'{node}: CAN bus'
    if not link.configured:
        return Status(STALE, name, 'bus closed: the node is not configured', link.interface)
    counts = bridge.summary_counts()
    state = BusState.DOWN if (link.reader_failure or not link.up) else bridge.bus_state
    level = {BusState.ACTIVE: OK, BusState.WARNING: WARN, BusState.PASSIVE: WARN}.get(
        state, ERROR
    )
    problems = {k: v for k, v in counts.items() if k.startswith(('malformed_', 'assembly_'))}
    if level == OK and (problems or counts.get('error_frames') or counts.get('samples_lost')):
        level = WARN
    message = f'bus {state.value}'
    if link.reader_failure:
        message += f' ({link.reader_failure})'
    elif not link.up:
        message += f' ({link.last_error or "not open yet"})'
    buffer, asked = link.receive_buffer_bytes, link.receive_buffer_requested_bytes
    if buffer is not None and buffer < asked:
        level = max(level, WARN)
        message += f'; receive buffer {buffer} bytes, below the {asked} asked for'
    items = {
        'interface': link.interface,
        'bus_type': link.bus_type,
        'state': state.value,
        'rx_frames_per_s': f'{link.rx_frames_per_s:.1f}',
        'tx_frames_per_s': f'{link.tx_frames_per_s:.1f}',
        'rx_frames': counts.get('rx_frames', 0),
        'tx_frames': counts.get('tx_frames', 0),
        'tx_failed': counts.get('tx_failed', 0),
        'error_frames': counts.get('error_frames', 0),
        'samples_lost': counts.get('samples_lost', 0),
        'samples_lost_in_window': bridge.faults.loss.lost_in_window,
        'reopened': max(link.opened - 1, 0),
        'receive_buffer_bytes': buffer,
        'receive_buffer_requested_bytes': asked,
    }
    items.update({f'error_{k}': v for k, v in bridge.error_causes.items()})
    items.update(problems)
    return Status(level, name, message, link.interface, key_values(items))


def _wheels(wheels: tuple[int, ...]) -> str:
    return ', '.join(str(w) for w in wheels) or 'none'


def robot_status(node: str, bridge: Bridge) -> Status:
    """Describe the robot: its own status frame, the e-stop, what holds it."""
    name = f'{node}: robot'
    status = bridge.faults.status
    latched = bridge.estop.latched
    held = bridge.faults.reason
    if status is None:
        message = 'no ROBOT_STATUS yet' + (f'; {held}' if held else '')
        return Status(ERROR if (held or latched) else STALE, name, message)
    state = (
        RobotState(status.state).name.lower()
        if status.state in RobotState._value2member_map_
        else f'state {status.state}'
    )
    fault = (
        FaultCode(status.fault_code).name.lower().replace('_', ' ')
        if status.fault_code in FaultCode._value2member_map_
        else f'code {status.fault_code}'
    )
    at_limit = bridge.faults.steering_at_limit
    level = ERROR if (held or latched) else WARN if at_limit else OK
    message = f'{state}, fault {fault}' + (f'; {held}' if held else '')
    if at_limit:
        # Not a fault: the firmware holds the module there; the guide's ICRs keep off it.
        message += f'; steering at its limit on wheel {_wheels(at_limit)}'
    items = {
        'mode': status.mode,
        'state': state,
        'fault_code': status.fault_code,
        'battery_voltage_v': f'{status.battery_voltage_v:.2f}',
        'estop_latched': latched,
        'held_by': held or 'nothing',
        'steering_disabled_wheels': _wheels(bridge.faults.steering_disabled),
        'steering_at_limit_wheels': _wheels(at_limit),
    }
    return Status(level, name, message, values=key_values(items))


def command_status(node: str, bridge: Bridge, forwarding: bool) -> Status:
    """Describe the commands: forwarded, or why stops go out instead."""
    counts = bridge.summary_counts()
    stops = {k: v for k, v in counts.items() if k.startswith('stops_')}
    timed_out = bridge.gate.timed_out
    latched = bridge.estop.latched
    level = WARN if (timed_out or latched or not forwarding) else OK
    if latched:
        message = 'e-stop latched: stop commands'
    elif bridge.faults.reason:
        message = f'held ({bridge.faults.reason}): stop commands'
        level = ERROR
    elif not forwarding:
        message = 'inactive: stop commands, nothing forwarded'
    elif timed_out:
        message = 'no commands: stop commands'
    else:
        message = 'forwarding commands'
    items = {
        'commands_forwarded': counts.get('commands_forwarded', 0),
        'command_timeouts': counts.get('command_timeouts', 0),
        'foreign_icr_commands': counts.get('foreign_icr_commands', 0),
        **stops,
    }
    return Status(level, f'{node}: commands', message, values=key_values(items))


def bridge_statuses(node: str, bridge: Bridge, link: LinkInfo, forwarding: bool) -> list[Status]:
    """Describe everything /diagnostics reports for the bridge."""
    return [
        bus_status(node, bridge, link),
        robot_status(node, bridge),
        command_status(node, bridge, forwarding),
    ]
