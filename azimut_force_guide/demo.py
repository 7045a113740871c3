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
The demo: a simulated trial with the real bridge and force-guide nodes in the loop.

By default everything runs in this process over an in-process python-can ``virtual`` bus: the
simulated AZIMUT-3 (sim/bus_runner.py), the CAN bridge, the force guide and a recorder writing
the trial's rosbag2. With ``processes=True`` the simulator, the bridge and the force guide run
as separate processes over a SocketCAN interface (vcan0), as on the robot's PC, or over
python-can's udp_multicast on a machine without CAN, and only the recorder runs here.
Afterwards the bag is read back (as ``analyze`` would) for the summary and the plots.
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
from dataclasses import dataclass
import datetime
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time
from typing import TextIO

from azimut_force_guide.analysis.bag_reader import read_trial_bag
from azimut_force_guide.analysis.report import write_report
from azimut_force_guide.analysis.summary import TrialSummary
from azimut_force_guide.errors import AzimutError
from azimut_force_guide.nodes.bringup import make_nodes
from azimut_force_guide.nodes.recorder import BagRecorderNode
from azimut_force_guide.nodes.simulator import SimulatorNode
from azimut_force_guide.resources import config_file, course_file
from azimut_force_guide.ros_domain import (
    check_demo_domain,
    DEMO_DOMAIN_ID,
    release_demo_domain,
)
from azimut_force_guide.sim.bus_runner import SimulationClock
from azimut_force_guide.sim.user import Course, load_course
import can
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message

__all__ = ['DemoOptions', 'run_demo']

# Topics whose publishers must be discovered before the simulated user starts pushing.
_READY_TOPICS = ('/joint_states', '/icr_command')
# Topics with one message per sample, and how long the end of a trial waits for them: every
# one the summary reads (the push from /handle_wrench, the estimate from /applied_wrench), or a
# message still on its way is missing from one run's numbers and not from the next one's.
_PER_SAMPLE_TOPICS = (
    '/sim/ground_truth/odom',
    '/joint_states',
    '/icr_command',
    '/cmd_twist',
    '/handle_wrench',
    '/applied_wrench',
)
_RECORDER_TAIL_S = 5.0


@dataclass(frozen=True)
class DemoOptions:
    """
    What to run.

    Attributes:
        course: Course name under config/courses/ or a course YAML.
        out_dir: The trial's folder is created inside (never overwritten).
        processes: Separate processes over a CAN bus instead of one process on a virtual bus.
        can_bus_type: The bus of the separate processes: 'socketcan' or 'udp_multicast'
            (python-can's, which crosses processes on a machine without CAN).
        can_interface: Its channel: a SocketCAN interface, or a multicast group.
        max_time_s: Simulated time limit of the trial.
        seed: Noise seed of the simulator.
        params_files: Extra ROS 2 parameters files, after config/azimut3.yaml and demo.yaml.
        progress_period_s: How often a progress line is printed (0: never).
        domain_id: DDS domain of the demo's nodes: not the robot's (0), so that a robot's
            bridge on the same host or network never sees the demo's commands.
        lockstep: The simulated robot waits for the answer to each sample and every node runs
            on the simulated clock: the same trial on any machine, at any load (one process
            only).
        startup_timeout_s: How long the nodes may take to come up (a slow or emulated
            machine needs more).

    """

    course: str = 'paper_fig12'
    out_dir: str = 'out'
    processes: bool = False
    can_bus_type: str = 'socketcan'
    can_interface: str = 'vcan0'
    max_time_s: float = 120.0
    seed: int = 0
    params_files: tuple[str, ...] = ()
    progress_period_s: float = 1.0
    domain_id: int = DEMO_DOMAIN_ID
    lockstep: bool = False
    startup_timeout_s: float = 60.0


def _params_files(options: DemoOptions) -> list[str]:
    return [
        str(config_file('azimut3.yaml')),
        str(config_file('demo.yaml')),
        *options.params_files,
    ]


def _ros_args(options: DemoOptions) -> list[str]:
    args = ['--ros-args']
    for path in _params_files(options):
        args += ['--params-file', path]
    return args


def _new_folder(options: DemoOptions, course_name: str) -> Path:
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    base = Path(options.out_dir) / f'{course_name}-{stamp}'
    folder, n = base, 1
    while folder.exists():  # two demos in one second: never reuse a trial's folder
        n += 1
        folder = base.with_name(f'{base.name}-{n}')
    try:
        folder.mkdir(parents=True)
    except OSError as error:
        raise AzimutError(f'{folder}: cannot create the trial folder: {error}') from error
    return folder


class _Progress:
    """
    One line per period of the clock, and one at the end: simulated position, speed, push.

    The clock is the trial's: wall time, or the simulated time in lockstep (where a trial of
    seconds can be over in less than a second of wall time).
    """

    def __init__(
        self,
        recorder: BagRecorderNode,
        period_s: float,
        out: TextIO,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._recorder = recorder
        self._period_s = period_s
        self._out = out
        self._clock = clock
        self._t0 = clock()
        self._next_s = self._t0 + period_s

    def tick(self, last: bool = False) -> None:
        """
        Print a line if a period has passed since the last (with last: in any case).

        Raises:
            AzimutError: The recording stopped (a full disk): the trial would go on unrecorded.

        """
        if self._recorder.error:
            raise AzimutError(f'demo: {self._recorder.error}')
        now = self._clock()
        if self._period_s <= 0 or (now < self._next_s and not last):
            return
        while self._next_s <= now:
            self._next_s += self._period_s
        line = f'  {now - self._t0:5.1f} s'
        truth = self._recorder.latest.get('/sim/ground_truth/odom')
        if truth is not None:
            odom = deserialize_message(truth, Odometry)
            p, t = odom.pose.pose.position, odom.twist.twist
            speed = math.hypot(t.linear.x, t.linear.y)
            line += f'  x {p.x:5.2f} y {p.y:5.2f} m  speed {speed:.2f} m/s'
        wrench = self._recorder.latest.get('/handle_wrench')
        if wrench is not None:
            w = deserialize_message(wrench, WrenchStamped).wrench
            line += (
                f'  push {math.hypot(w.force.x, w.force.y):4.1f} N  twist {w.torque.z:5.2f} N m'
            )
        print(line, file=self._out, flush=True)


def _wait_for(predicate, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AzimutError(f'demo: {what} within {timeout_s:g} s')
        time.sleep(0.05)


def _wait_for_the_recorder(recorder: BagRecorderNode, samples: int) -> None:
    """Until the bag holds every sample's messages, or a few seconds have passed."""
    deadline = time.monotonic() + _RECORDER_TAIL_S
    while time.monotonic() < deadline:
        counts = recorder.counts
        if all(counts[topic] >= samples for topic in _PER_SAMPLE_TOPICS):
            return
        time.sleep(0.02)


def _virtual_bus(channel: str, preserve_timestamps: bool):
    def factory() -> can.BusABC:
        return can.Bus(
            interface='virtual',
            channel=channel,
            receive_own_messages=False,
            preserve_timestamps=preserve_timestamps,
        )

    return factory


def _run_in_process(options, context, recorder, executor, progress, clock) -> None:
    channel = f'azimut-demo-{os.getpid()}-{id(recorder)}'
    common = [
        Parameter('can_bus_type', value='virtual'),
        Parameter('can_interface', value=channel),
    ]
    # In lockstep the frames keep the simulated robot's stamps (its clock is the simulated one).
    bus = _virtual_bus(channel, preserve_timestamps=clock is not None)
    nodes = make_nodes(bus_factory=bus, clock=clock, context=context, parameter_overrides=common)
    sim = SimulatorNode(
        bus_factory=bus,
        start=False,
        lockstep=clock,
        context=context,
        parameter_overrides=common
        + [
            Parameter('course', value=options.course),
            Parameter('seed', value=options.seed),
            Parameter('max_time_s', value=float(options.max_time_s)),
            Parameter('exit_when_done', value=False),
        ],
    )
    nodes.append(sim)
    try:
        for node in nodes:
            executor.add_node(node)
        _wait_for(
            lambda: recorder.publishers_ready(_READY_TOPICS) and nodes[0].bus_up,
            options.startup_timeout_s,
            'the bridge and the force guide did not come up',
        )
        sim.start()
        while not sim.simulator.finished.wait(0.05):
            progress.tick()
        progress.tick(last=True)
        if sim.simulator.error:
            raise AzimutError(f'simulated robot stopped: {sim.simulator.error}')
        _wait_for_the_recorder(recorder, sim.simulator.samples_sent)
    finally:
        for node in reversed(nodes):
            getattr(node, 'close', lambda: None)()  # the simulator, then the bridge's last stop
        time.sleep(0.2)  # the bridge's last stop reaches the recorder
        for node in nodes:
            executor.remove_node(node)
            node.destroy_node()


def _spawn(command: str, ros_args: list[str], log_path: Path, domain_id: int) -> subprocess.Popen:
    log = open(log_path, 'w', encoding='utf-8')  # noqa: SIM115 - closed by _stop_process
    process = subprocess.Popen(
        [sys.executable, '-m', 'azimut_force_guide', command, *ros_args],
        stdout=log,
        stderr=subprocess.STDOUT,
        env={**os.environ, 'PYTHONUNBUFFERED': '1', 'ROS_DOMAIN_ID': str(domain_id)},
    )
    process.log = log  # type: ignore[attr-defined]
    return process


def _stop_process(process: subprocess.Popen, timeout_s: float = 15.0) -> int:
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    process.log.close()  # type: ignore[attr-defined]
    return process.returncode


def _run_as_processes(options, folder, recorder, progress) -> None:
    # The robot's layout: bringup (bridge and guide in one process) and the simulated robot
    # as another, over SocketCAN (or udp_multicast where the machine has no CAN).
    ros_args = _ros_args(options)
    interface = ['-p', f'can_interface:={options.can_interface}']
    interface += ['-p', f'can_bus_type:={options.can_bus_type}']
    processes = {}
    try:
        processes['bringup'] = _spawn(
            'bringup', ros_args + interface, folder / 'bringup.log', options.domain_id
        )
        _wait_for(
            lambda: (
                recorder.publishers_ready(_READY_TOPICS)
                or any(p.poll() is not None for p in processes.values())
            ),
            options.startup_timeout_s,
            'bringup did not come up',
        )
        for name, process in processes.items():
            if process.poll() is not None:
                raise AzimutError(f'demo: {name} exited early, see {folder / (name + ".log")}')
        sim_args = interface + [
            '-p',
            f'course:={options.course}',
            '-p',
            f'seed:={options.seed}',
            '-p',
            f'max_time_s:={float(options.max_time_s)}',
        ]
        sim = _spawn('sim', ros_args + sim_args, folder / 'simulator.log', options.domain_id)
        processes['simulator'] = sim
        while sim.poll() is None:
            progress.tick()
            time.sleep(0.05)
        progress.tick(last=True)
        if sim.returncode != 0:
            raise AzimutError(f'demo: the simulator failed, see {folder / "simulator.log"}')
        time.sleep(0.3)  # the last messages reach the recorder
    finally:
        codes = {name: _stop_process(p) for name, p in processes.items()}
        bad = {name: code for name, code in codes.items() if code not in (0, None)}
        if bad:
            print(f'demo: exit codes {bad} (logs in {folder})', file=sys.stderr)


def run_demo(options: DemoOptions, out: TextIO | None = None) -> TrialSummary:
    """
    Run a simulated trial, record it, summarise and plot it; return the summary.

    Raises:
        AzimutError: Bad course or parameters, a node or the simulator failed.

    """
    out = out if out is not None else sys.stdout  # the stream of now, not of import time
    if options.lockstep and options.processes:
        raise AzimutError('demo: --lockstep needs one process (processes cannot share its clock)')
    course = load_course(course_file(options.course))
    try:
        claimed = check_demo_domain(options.domain_id)
    except ValueError as error:
        raise AzimutError(f'demo: {error}') from None
    try:
        return _run_trial(options, course, out)
    finally:
        if claimed:  # only ours: a refused demo must not free the running one's domain
            release_demo_domain(options.domain_id)


def _run_trial(options: DemoOptions, course: Course, out: TextIO) -> TrialSummary:
    folder = _new_folder(options, course.name)
    bag = folder / 'bag'
    mode = (
        (
            f'separate processes over {options.can_bus_type} {options.can_interface}'
            if options.processes
            else 'one process, in-process virtual CAN bus'
        )
        + f', DDS domain {options.domain_id}'
        + (', lockstep' if options.lockstep else '')
    )
    print(f'Simulated trial on course {course.name} ({mode}); recording {bag}', file=out)
    context = rclpy.Context()
    rclpy.init(args=_ros_args(options), context=context, domain_id=options.domain_id)
    executor = SingleThreadedExecutor(context=context)
    recorder = spinner = None
    try:
        recorder = BagRecorderNode(bag, context=context)
        executor.add_node(recorder)
        spinner = threading.Thread(target=executor.spin, name='demo-executor', daemon=True)
        spinner.start()
        # Lockstep: every node, and the progress lines, on the simulated robot's clock.
        clock = SimulationClock() if options.lockstep else None
        progress = _Progress(
            recorder, options.progress_period_s, out, clock or time.monotonic
        )
        if options.processes:
            _run_as_processes(options, folder, recorder, progress)
        else:
            _run_in_process(options, context, recorder, executor, progress, clock)
    finally:
        # The spin thread must be out before the recorder is destroyed (a node destroyed under
        # a waiting executor kills its thread); a slow machine takes seconds to notice.
        executor.shutdown(timeout_sec=60.0)
        if spinner is not None:
            spinner.join(60.0)
        try:
            if recorder is not None:
                recorder.close()  # raises when the recording stopped early: after the rest
        finally:
            if recorder is not None:
                recorder.destroy_node()
            context.try_shutdown()
    data = dataclasses.replace(read_trial_bag(bag), obstacle=course.obstacle)
    metrics, plots = write_report(data, folder)
    print('Trial summary:', *(f'  {line}' for line in metrics.lines()), sep='\n', file=out)
    print(f'Plots: {", ".join(p.name for p in plots)} in {folder}', file=out)
    print(f'Bag (rosbag2, MCAP): {bag}   (on a ROS PC: ros2 bag info {bag})', file=out)
    return metrics.summary
