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

"""What the benchmarks share: robot traffic, pacing, the machine's description, results."""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import json
import os
from pathlib import Path
import platform
import subprocess
import sys
import time

from azimut_force_guide.core.geometry import WheelEncoders
from azimut_force_guide.protocol.candump import read_candump
from azimut_force_guide.protocol.codec import AzimutCodec
from azimut_force_guide.protocol.messages import RobotStatus, WheelState
from azimut_force_guide.resources import package_data_file
from azimut_force_guide.ros_domain import use_private_domain
import can
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / 'bench' / 'results'
ICR_COMMAND_ID = 0x100
STEER_IDS = frozenset(range(0x110, 0x114))
# 768 = 3 x 256 samples of the example trial: cycling them keeps the 8-bit counter continuous.
CYCLE_SAMPLES = 768
TRIAL_RATE_HZ = 100.0  # the example trial's sample rate (example_push.json)
STATUS_RATE_HZ = 10.0  # ROBOT_STATUS's rate (the DBC's comment)
_COUNTER_MODULO = 256
# How far a resampled cycle's time may stretch from the motion's: its wheels then roll up to 2 %
# more or less than their speeds say, a wheel radius 2 % off (the order of a tyre's wear and
# load), 10 mm/s at the trial's top 0.505 m/s against the bridge's wheel-speed hold at 50 mm/s.
_TIME_SCALE_TOLERANCE = 0.02
# Laps of a cycle prepared for playing at most: past them the encoders jump back (the bridge
# then holds the robot: a wheel speed its encoder does not show). 800 s at 100 Hz.
MAX_LAPS = 100


def sample_frames(rate_hz: float = TRIAL_RATE_HZ) -> list[list[tuple[int, bytes]]]:
    """
    Give the robot's frames of the example trial, one list per sample, sampled at rate_hz.

    At the trial's own rate these are its frames (see trial_frames). At another rate they are
    the same motion sampled at that rate (see resampled): played faster, the recorded samples
    would be a robot whose joints move rate_hz / 100 times faster, and at 1 kHz the guide's
    plausibility check rightly faults on their steer-angle jumps.
    """
    samples = trial_frames()
    if rate_hz == TRIAL_RATE_HZ:
        return samples
    return resampled(samples, rate_hz)


def trial_frames() -> list[list[tuple[int, bytes]]]:
    """
    Read the robot's frames of the example trial, one list per sample, in the robot's order.

    A sample is what the robot sent in one period, as logged: its four STEER_STATE frames,
    then its WHEEL_STATE frames, HANDLE_WRENCH and (at 10 Hz) ROBOT_STATUS. (Cutting after the
    fourth STEER_STATE frame instead would move each sample's other frames to the front of the
    next one's, ahead of its STEER_STATE frames: a burst the robot never sends, which the
    bridge works through before it sees the sample.)
    """
    samples: list[list[tuple[int, bytes]]] = []
    current: list[tuple[int, bytes]] = []
    for frame in read_candump(package_data_file('example_push.log')):
        if frame.arbitration_id == ICR_COMMAND_ID:
            continue  # the PC's command of the sample: the nodes under test send their own
        if frame.arbitration_id == min(STEER_IDS) and any(i in STEER_IDS for i, _ in current):
            samples.append(current)
            current = []
        current.append((frame.arbitration_id, frame.data))
    return samples[:CYCLE_SAMPLES]


def _frame_key(record) -> tuple:
    """Which frame a record is: its type and, for the per-wheel ones, its wheel."""
    return (type(record), getattr(record, 'wheel', None))


def _interpolated(record, later, fraction: float, counter: int):
    """One record between two of the same frame: numbers interpolated, flags of the first."""
    changes = {'counter': counter}
    for field in dataclasses.fields(record):
        value = getattr(record, field.name)
        if isinstance(value, float):
            changes[field.name] = value + (getattr(later, field.name) - value) * fraction
    if isinstance(record, WheelState):
        # int32 counts that wrap: the step is the short way round.
        step = (later.encoder_counts - record.encoder_counts + 2**31) % 2**32 - 2**31
        counts = record.encoder_counts + round(step * fraction)
        changes['encoder_counts'] = (counts + 2**31) % 2**32 - 2**31
    return dataclasses.replace(record, **changes)


def _int32(counts: int) -> int:
    return (counts + 2**31) % 2**32 - 2**31


def lap_advance_counts(samples: list, rate_hz: float) -> dict[int, int]:
    """
    Each wheel's encoder advance over one lap of a cycle of samples, its closing period included.

    Cycled as recorded, the encoders would jump back to the lap's first counts at every lap: a
    robot that teleports, which the bridge's wheel-speed check rightly holds. Each lap played
    with the counts shifted by this rolls on from the last: over the closing period (last
    sample to the next lap's first) the wheel rolls the mean of the two speeds, as between any
    two samples.

    Args:
        samples: The cycle's samples ((id, data) frames each).
        rate_hz: Their sample rate.

    """
    codec = AzimutCodec()
    encoders = WheelEncoders()
    metres_per_count = 2.0 * np.pi * encoders.wheel_radius_m / encoders.encoder_counts_per_rev
    first: dict[int, WheelState] = {}
    last: dict[int, WheelState] = {}
    advance: dict[int, int] = {}
    for sample in samples:
        for frame_id, data in sample:
            record = codec.decode(frame_id, bytes(data))
            if not isinstance(record, WheelState):
                continue
            wheel = record.wheel
            if wheel in last:
                advance[wheel] += _int32(record.encoder_counts - last[wheel].encoder_counts)
            else:
                first[wheel], advance[wheel] = record, 0
            last[wheel] = record
    for wheel, step in advance.items():
        closing_m = 0.5 * (last[wheel].wheel_speed_m_s + first[wheel].wheel_speed_m_s) / rate_hz
        advance[wheel] = step + round(closing_m / metres_per_count)
    return advance


def _encoders_shifted(record, advance: dict[int, int], laps: int):
    if not isinstance(record, WheelState) or not laps:
        return record
    counts = _int32(record.encoder_counts + laps * advance[record.wheel])
    return dataclasses.replace(record, encoder_counts=counts)


def lap(
    samples: list, advance: dict[int, int], laps: int, codec: AzimutCodec
) -> list[list[tuple[int, bytes]]]:
    """Give the cycle's samples as played ``laps`` laps on: encoder counts shifted."""
    if not laps:
        return samples
    wheel_ids = {codec.frame_id(WheelState, wheel) for wheel in advance}
    return [
        [
            codec.encode(_encoders_shifted(codec.decode(i, bytes(d)), advance, laps))
            if i in wheel_ids
            else (i, d)
            for i, d in sample
        ]
        for sample in samples
    ]


def looped_messages(samples: list, rate_hz: float, count: int) -> list[list[can.Message]]:
    """
    Prepare the messages of count samples of a cycle (at most MAX_LAPS laps, then again).

    Each lap's encoders roll on from the last (see lap_advance_counts): prepared before the
    play, so that a lap costs the player no more than the one before.
    """
    advance = lap_advance_counts(samples, rate_hz)
    laps = min(-(-count // len(samples)), MAX_LAPS)
    codec = AzimutCodec()  # one DBC load, not one a lap
    return [messages(s) for k in range(laps) for s in lap(samples, advance, k, codec)]


def cycle_length(trial_samples: int, rate_hz: float) -> tuple[int, int]:
    """
    Give the samples of a cycle at rate_hz, and the laps of the trial it plays.

    Whole counter periods (256 samples) holding the fewest laps of a trial of trial_samples
    (at TRIAL_RATE_HZ) that make its time within _TIME_SCALE_TOLERANCE of theirs.

    Raises:
        ValueError: no number of laps up to 256 (one whole sample a lap) does.

    """
    per_lap = trial_samples * rate_hz / TRIAL_RATE_HZ
    for laps in range(1, _COUNTER_MODULO + 1):
        count = max(round(laps * per_lap / _COUNTER_MODULO), 1) * _COUNTER_MODULO
        if abs(count / (laps * per_lap) - 1.0) <= _TIME_SCALE_TOLERANCE:
            return count, laps
    raise ValueError(
        f'{rate_hz!r} Hz is too low for the trial: no cycle of whole counter periods plays '
        f'its motion within {_TIME_SCALE_TOLERANCE:.0%} of its time'
    )


def resampled(samples: list, rate_hz: float) -> list[list[tuple[int, bytes]]]:
    """
    Sample the trial's motion at rate_hz: what the robot would send doing it at that rate.

    Each output sample lies between two of the trial's samples (the cycle wraps from its last
    to its first), its numbers interpolated linearly, its flags the earlier sample's, every
    frame's counter the output sample's own. ROBOT_STATUS stays at 10 Hz. The cycle is a
    whole number of counter periods (256 samples), as the trial's is, so that cycling it
    keeps the counters continuous, and holds as many laps of the trial as put that on time
    (see cycle_length): one lap of 256 samples at 43 Hz would be the motion 1.3 times too
    fast, wheels rolling further than their speeds say, which the bridge rightly holds.

    Raises:
        ValueError: rate_hz is not a positive rate, or too low for a cycle on time.

    """
    if not rate_hz > 0.0:
        raise ValueError(f'rate_hz must be positive, not {rate_hz!r}')
    codec = AzimutCodec()
    decoded = [[codec.decode(frame_id, bytes(data)) for frame_id, data in s] for s in samples]
    status = next(r for s in decoded for r in s if isinstance(r, RobotStatus))
    length = len(decoded)
    # Each lap of the trial, and the closing segment from its last sample to the next lap's
    # first, rolls on from the one before.
    advance = lap_advance_counts(samples, TRIAL_RATE_HZ)
    count, trial_laps = cycle_length(length, rate_hz)
    status_every = max(round(rate_hz / STATUS_RATE_HZ), 1)
    out = []
    for n in range(count):
        trial_lap, position = divmod(n * trial_laps * length / count, length)
        trial_lap = int(trial_lap)
        first = int(position)
        fraction = position - first
        if first + 1 < length:
            following = [_encoders_shifted(r, advance, trial_lap) for r in decoded[first + 1]]
        else:
            following = [_encoders_shifted(r, advance, trial_lap + 1) for r in decoded[0]]
        later = {_frame_key(r): r for r in following}
        frames = [
            codec.encode(
                _interpolated(
                    _encoders_shifted(record, advance, trial_lap),
                    later[_frame_key(record)],
                    fraction,
                    n % _COUNTER_MODULO,
                )
            )
            for record in decoded[first]
            if not isinstance(record, RobotStatus)  # at its own rate, below
        ]
        if n % status_every == 0:
            counter = (n // status_every) % _COUNTER_MODULO
            frames.append(codec.encode(dataclasses.replace(status, counter=counter)))
        out.append(frames)
    return out


class StreamedLaps:
    """
    The samples of lap after lap as ``play`` reads them, each lap made when it is reached.

    Only one lap is held (looped_messages holds up to MAX_LAPS laps of messages, 160 MiB at
    100 laps): for bench.memory, whose player shares the bridge's process, so that its RSS is
    the bridge's, not the traffic's. Each lap rolls on from the last, as looped_messages' do.
    """

    def __init__(self, samples: list, rate_hz: float, laps: int = 10**6) -> None:
        self._samples = samples
        self._advance = lap_advance_counts(samples, rate_hz)
        self._codec = AzimutCodec()
        self._laps = laps
        self._current: tuple[int, list] = (-1, [])

    def __len__(self) -> int:
        """Count the samples of all the laps."""
        return len(self._samples) * self._laps

    def __getitem__(self, n: int) -> list[can.Message]:
        """Give the messages of sample n (its lap made if it is a new one)."""
        k, i = divmod(n, len(self._samples))
        if self._current[0] != k:
            self._current = (k, lap(self._samples, self._advance, k, self._codec))
        return messages(self._current[1][i])


def messages(sample: list[tuple[int, bytes]]) -> list[can.Message]:
    """python-can messages of one sample."""
    return [can.Message(arbitration_id=i, data=d, is_extended_id=False) for i, d in sample]


def paced_send(bus: can.BusABC, samples: list, rate_hz: float, count: int, stop=None) -> int:
    """Prepare count samples of a cycle (looped_messages), then play them (play)."""
    return play(bus, looped_messages(samples, rate_hz, count), rate_hz, count, stop)


def play(bus: can.BusABC, prepared: list, rate_hz: float, count: int, stop=None) -> int:
    """
    Send count prepared samples (cycling) at rate_hz on an absolute schedule.

    A late sample is sent at once (the robot's firmware does not skip), so a stall shows up as
    a burst and as latency, not as a lower rate.

    Returns:
        The frames lost.

    """
    period_s = 1.0 / rate_hz
    start = time.monotonic()
    lost = 0
    for n in range(count):
        if stop is not None and stop.is_set():
            break
        delay = start + n * period_s - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        for message in prepared[n % len(prepared)]:
            try:
                bus.send(message)
            except can.CanError:
                lost += 1
    return lost


def percentiles_us(values_s) -> dict:
    """p50 / p99 / max / mean in microseconds, and the count."""
    values = np.asarray(values_s, dtype=float) * 1e6
    if values.size == 0:
        return {'count': 0}
    return {
        'count': int(values.size),
        'p50_us': float(np.percentile(values, 50)),
        'p99_us': float(np.percentile(values, 99)),
        'max_us': float(values.max()),
        'mean_us': float(values.mean()),
    }


def in_emulated_guest() -> bool:
    """Tell whether this runs in the QEMU guest of tools/vcan_guest (TCG, no KVM)."""
    try:
        return (
            'QEMU' in Path('/proc/cpuinfo').read_text()
            or 'qemu' in Path('/sys/class/dmi/id/sys_vendor').read_text().lower()
        )
    except OSError:
        return False


def _git(*args: str) -> str:
    try:
        return subprocess.run(
            ['git', *args], capture_output=True, text=True, check=False, cwd=ROOT
        ).stdout
    except OSError:
        return ''


def source_state() -> dict:
    """
    Name the code a benchmark measures: the commit, and the uncommitted changes' hash if any.

    A result made on a dirty tree says so (``dirty``, ``diff_sha256`` of ``git diff HEAD``):
    the commit alone would name code that was not the code measured.
    """
    diff = _git('diff', 'HEAD', '--', '.', ':(exclude)bench/results')
    return {
        'commit': _git('rev-parse', 'HEAD').strip(),
        'dirty': bool(diff),
        'diff_sha256': hashlib.sha256(diff.encode()).hexdigest() if diff else '',
    }


# Taken when the benchmark starts: a commit made while it runs is not what it measured.
_SOURCE = source_state()
# A benchmark's nodes (and the processes it starts) on a domain of its own, before any rclpy
# context starts: never the robot's graph, nor a test session's beside it (their nodes share
# names, and a benchmark's memory and timing were those of both).
use_private_domain()


def machine() -> dict:
    """Say where a benchmark ran, and on what code (the code as it started; the date now)."""
    return {
        'date': datetime.datetime.now(datetime.UTC).isoformat(timespec='seconds'),
        'host': platform.node(),
        'kernel': platform.release(),
        'cpus': os.cpu_count(),
        'python': platform.python_version(),
        'emulated_guest': in_emulated_guest(),
        **_SOURCE,
    }


def write_result(name: str, result: dict, where: dict | None = None) -> Path:
    """
    Write bench/results/<name>.json (with the machine) and return its path.

    where is the machine record (machine()) to write: one for every file of a run, so that
    their dates agree and the report knows them for one run's; None takes it now.
    """
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f'{name}.json'
    record = machine() if where is None else where
    path.write_text(json.dumps({'machine': record, **result}, indent=2) + '\n')
    return path


def cpu_seconds(pid: int | None = None) -> float:
    """User + system CPU time of a process (this one by default), s."""
    if pid is None:
        times = os.times()
        return times.user + times.system
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    ticks = os.sysconf('SC_CLK_TCK')
    return (int(fields[11]) + int(fields[12])) / ticks


def rss_kib(pid: int) -> int:
    """Resident set size of a process, KiB."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1])
    raise RuntimeError(f'no VmRSS for {pid}')


def table(rows: list[list], header: list[str]) -> str:
    """Format a Markdown table."""
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(str(c) for c in row) + ' |' for row in rows]
    return '\n'.join(lines)


def python() -> str:
    """Give this interpreter (the venv's)."""
    return sys.executable


def start_force_guide() -> subprocess.Popen:
    """Start the real force_guide node as its own process, enabled, tolerant of VM stalls."""
    return subprocess.Popen(
        [
            python(),
            '-m',
            'azimut_force_guide',
            'force-guide',
            '--ros-args',
            '-p',
            'auto_enable:=true',
            '-p',
            'input_timeout_s:=0.2',
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


class JointStateFeeder:
    """Publishes the example trial's samples on joint_states at a fixed rate (rclpy)."""

    def __init__(self, node, torque_nm: np.ndarray, steer_angle_rad: np.ndarray) -> None:
        from sensor_msgs.msg import JointState

        self._type = JointState
        self._node = node
        self._torque = torque_nm
        self._angle = steer_angle_rad
        self.publisher = node.create_publisher(JointState, 'joint_states', 10)
        self._names = [
            f'{w}_steer_joint' for w in ('front_left', 'rear_left', 'rear_right', 'front_right')
        ]

    def wait_for_subscriber(self, timeout_s: float = 60.0) -> None:
        """Until the force guide has subscribed (plus a moment for it to settle)."""
        deadline = time.monotonic() + timeout_s
        while self.publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(2.0)

    def run(self, rate_hz: float, count: int | None = None, stop=None) -> int:
        """Publish count samples (or until stop is set) on an absolute schedule; return n."""
        start, n = time.monotonic(), 0
        while (count is None or n < count) and not (stop is not None and stop.is_set()):
            delay = start + n / rate_hz - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            message = self._type(name=self._names)
            message.header.stamp = self._node.get_clock().now().to_msg()
            message.position = [float(a) for a in self._angle[n % len(self._angle)]]
            message.effort = [float(t) for t in self._torque[n % len(self._torque)]]
            message.velocity = [0.0] * 4
            self.publisher.publish(message)
            n += 1
        return n


def core_rows(result: dict) -> list[list]:
    """Table rows of the core-cost result."""
    rows = []
    for label, part in (('paper', result), ('robot', result.get('robot'))):
        if part is None:
            continue
        for name in ('pipeline', 'naive'):
            rows.append(
                [
                    f'{name} ({label} configuration)',
                    part[name]['count'],
                    f'{part[name]["mean_us"]:.1f}',
                    f'{part[name]["p99_us"]:.1f}',
                ]
            )
    return rows
