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

"""The package's one command-line front door: ``python3 -m azimut_force_guide <command>``."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import contextlib
import os
import random
import signal
import sys
import tempfile

from azimut_force_guide.errors import AzimutError, OutputClosedError

__all__ = ['main']


def _replay(args: argparse.Namespace) -> int:
    # Imported here so that `--help` stays fast and commands load only what they use.
    from azimut_force_guide.protocol.codec import AzimutCodec
    from azimut_force_guide.replay import (
        load_pipeline_params,
        print_summary,
        replay_batches,
        ReplayStats,
        ReplayTotals,
        write_csv_batches,
    )

    params = load_pipeline_params(args.params_file)
    codec = AzimutCodec(args.dbc)
    stats = ReplayStats()
    totals = ReplayTotals()

    def kept():
        # Each block is counted into the totals and let go: memory stays flat with the log.
        return (totals.add_batch(b) for b in replay_batches(args.log, params, codec, stats))

    def require_samples() -> None:
        # A log of another bus (or an empty one) is not a trial: no CSV, and a non-zero exit.
        if not totals.rows:
            raise AzimutError(
                f'{args.log}: no complete sample in {stats.frames} frames (is it a log of '
                "AZIMUT-3's bus?)"
            )

    def write(out) -> None:
        write_csv_batches(kept(), out, in_worker=True)
        require_samples()

    # --csv /dev/stdout (or a path that is stdout's file) is --csv -: written through
    # stdout itself, the summary on stderr (a second handle would write over the same file).
    to_stdout = args.csv == '-' or (args.csv is not None and _is_stdout(args.csv))
    summary_out = sys.stderr if to_stdout else sys.stdout
    if args.csv is None:
        for _ in kept():
            pass
        require_samples()
    elif to_stdout:
        write(sys.stdout)
    else:
        _write_atomically(args.csv, write, inputs=(args.log, args.params_file, args.dbc))
    if not args.quiet:
        print_summary(stats, totals, summary_out)
        if params.compensates_inertia:
            print(
                'note: the inertia compensation does not run in the replay (the CSV is of '
                'the torques and angles alone); on the robot it adds the wheel odometry',
                file=summary_out,
            )
    return 0


def _default_channel(bus_type: str) -> str:
    if bus_type == 'socketcan':
        return 'vcan0'
    # A group of the run's own (the demo prints it): on python-can's default group two demos
    # on one LAN (TTL 1) would each take the other's commands as a second master. (Not two on
    # one host: Linux gives every socket bound to python-can's port any group joined there.)
    return f'239.74.{random.randrange(1, 251)}.{random.randrange(1, 251)}'


def _demo(args: argparse.Namespace) -> int:
    from azimut_force_guide.demo import DemoOptions, run_demo

    options = DemoOptions(
        course=args.course,
        out_dir=args.out,
        processes=args.processes,
        can_bus_type=args.bus_type,
        can_interface=args.can_interface or _default_channel(args.bus_type),
        max_time_s=args.max_time if args.max_time is not None else 120.0,
        seed=args.seed,
        params_files=tuple(args.params_file or ()),
        progress_period_s=0.0 if args.quiet else 1.0,
        domain_id=args.domain_id,
        lockstep=args.lockstep,
        startup_timeout_s=args.startup_timeout,
    )
    with _terminate_as_interrupt():
        summary = run_demo(options)
    # Short of the goal is a failure, unless a time limit was asked for.
    return 0 if summary.reached_goal or args.max_time is not None else 1


@contextlib.contextmanager
def _terminate_as_interrupt():
    # SIGTERM (kill, timeout, a CI job cancelled) as Ctrl-C: the demo's cleanup runs, the
    # bag is finished (its metadata and last chunk written) and its child processes stopped.
    # Python's default had ended the process at once, the bag unreadable.
    def interrupt(*_) -> None:
        # Once: a second SIGTERM must not break off the cleanup the first began.
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _is_bag(path: str) -> bool:
    return os.path.isdir(path) or path.endswith(('.mcap', '.db3'))


def _analyze(args: argparse.Namespace) -> int:
    import dataclasses
    from pathlib import Path

    from azimut_force_guide.analysis.report import write_report

    source = args.input
    if not os.path.exists(source):
        raise AzimutError(f'{source}: no such file or folder')
    if _is_bag(source):
        from azimut_force_guide.analysis.bag_reader import read_trial_bag

        if args.replay:
            raise AzimutError(
                f'{source}: --replay compares the frames of a candump log; a bag has the '
                "guide's own icr_command already"
            )

        # A bag folder; for its .mcap/.db3 file, the folder with its metadata.yaml.
        folder = source if os.path.isdir(source) else os.path.dirname(os.path.abspath(source))
        data = read_trial_bag(folder)
        kind = 'rosbag2'
    else:
        from azimut_force_guide.analysis.can_log import read_trial_log
        from azimut_force_guide.replay import load_pipeline_params

        data = read_trial_log(
            source, load_pipeline_params(args.params_file), compare_replay=args.replay
        )
        kind = 'candump log'
    if args.course:
        from azimut_force_guide.resources import course_file
        from azimut_force_guide.sim.user import load_course

        course = load_course(course_file(args.course))
        data = dataclasses.replace(data, course=course.waypoints, obstacle=course.obstacle)
    out = Path(args.out or f'{os.path.normpath(source)}_analysis')
    metrics, plots = write_report(data, out)
    print(f'{source} ({kind}):')
    print(*(f'  {line}' for line in metrics.lines()), sep='\n')
    print(f'Plots, summary.txt and metrics.json in {out}: {", ".join(p.name for p in plots)}')
    return 0


ROBOT_FILE_HEADER = """\
The parameters of the azimut_force_guide nodes on AZIMUT-3, every one with its unit and range:
    ros2 launch azimut_force_guide force_guide.launch.py params_file:=THIS_FILE
Parameters several nodes declare are set once, under /**; each node's own under /**/<node>
(any namespace). To change a value in another file given after this one, set it under the
same section: rclpy applies the sections in the order they first appear. Written from the
declarations by `python3 -m azimut_force_guide params-file` (copy it and edit the copy)."""


def _params_file(args: argparse.Namespace) -> int:
    from azimut_force_guide.parameters import (
        robot_file_sections,
        robot_profile_notes,
        robot_profile_values,
    )
    from azimut_force_guide.params_file import render_parameters_file

    if args.markdown:
        from azimut_force_guide.parameter_table import render_parameter_tables

        text = render_parameter_tables()
    else:
        text = render_parameters_file(
            robot_file_sections(), robot_profile_values(), ROBOT_FILE_HEADER, robot_profile_notes()
        )
    if args.out:
        _write_atomically(args.out, lambda out: out.write(text))
    else:
        sys.stdout.write(text)
    return 0


# Commands that run ROS nodes: everything after the command goes to rclpy untouched (argparse
# would take --ros-args for one of its own options).
_NODE_COMMANDS = {
    'bridge': 'can_bridge',
    'force-guide': 'force_guide',
    'bringup': 'bringup',
    'sim': 'simulator',
}

# `sim` also takes plain options (before any --ros-args), each one a parameter of the node.
_SIM_OPTIONS = {
    '--can-interface': 'can_interface',
    '--bus-type': 'can_bus_type',
    '--course': 'course',
    '--seed': 'seed',
    '--max-time': 'max_time_s',
    '--rate-hz': 'rate_hz',
}


def _sim_arguments(argv: Sequence[str]) -> list[str]:
    """Plain `sim` options -> ROS arguments (-p name:=value), appended after any --ros-args."""
    from azimut_force_guide.parameter_fields import DOUBLE, INTEGER, STRING
    from azimut_force_guide.parameters import SIMULATOR_PARAMETERS
    from azimut_force_guide.params_file import yaml_value

    # Each value with its declared type: rcl reads a -p value as YAML, and `60` for a double
    # is refused, `12` for a string is an integer.
    names = set(_SIM_OPTIONS.values())
    types = {DOUBLE: float, INTEGER: int, STRING: str}
    kinds = {s.name: types[s.kind] for s in SIMULATOR_PARAMETERS if s.name in names}
    argv = list(argv)
    split = argv.index('--ros-args') if '--ros-args' in argv else len(argv)
    plain, ros = argv[:split], argv[split:]
    parser = argparse.ArgumentParser(prog='python3 -m azimut_force_guide sim')
    for option, name in _SIM_OPTIONS.items():
        parser.add_argument(option, dest=name, metavar=name.upper(), type=kinds[name])
    parsed = parser.parse_args(plain)
    extra = []
    for name in _SIM_OPTIONS.values():
        value = getattr(parsed, name)
        if value is not None:
            extra += ['-p', f'{name}:={yaml_value(value)}']
    if not extra:
        return ros
    return (ros or ['--ros-args']) + extra


def _run_node(command: str, ros_args: Sequence[str]) -> int:
    from azimut_force_guide.entry_points import run_node_module

    if command == 'sim':
        ros_args = _sim_arguments(ros_args)
    return run_node_module(_NODE_COMMANDS[command], [sys.argv[0], *ros_args])


def _is_stdout(path: str) -> bool:
    try:
        return os.path.samestat(os.stat(path), os.fstat(sys.stdout.fileno()))
    except (OSError, ValueError, AttributeError):
        return False  # no such file, or stdout is not a file (a captured stream)


def _same_file(first: str, second: str) -> bool:
    try:
        return os.path.samefile(first, second)
    except OSError:
        return False  # one of them does not exist (yet)


def _write_atomically(path: str, write, inputs: Sequence[str | None] = ()) -> None:
    """
    Write through a temporary file renamed at the end: a failed run leaves no half CSV.

    A symlink is written through, not replaced; a device or a FIFO (/dev/null, /dev/stdout)
    is written to, never replaced by a file; an output that is one of the inputs is refused.
    """
    for source in inputs:
        if source and _same_file(source, path):
            raise AzimutError(f'{path}: is the input {source}: refusing to write over it')
    target = os.path.realpath(path)
    # A device or a FIFO (os.path.isfile follows the links), or a path through /dev or /proc
    # (/dev/stdout redirected to a file: replacing that file would leave the shell writing to
    # the old one): written to in place.
    special = os.path.exists(path) and not os.path.isfile(path)
    if special or os.path.abspath(path).startswith(('/dev/', '/proc/')):
        try:
            with open(path, 'w', encoding='utf-8', newline='') as out:
                write(out)
        except OSError as error:
            raise AzimutError(f'{path}: cannot write: {error.strerror or error}') from error
        return
    directory = os.path.dirname(target)
    try:
        handle, temporary = tempfile.mkstemp(prefix='.replay-', suffix='.csv', dir=directory)
    except OSError as error:
        raise AzimutError(f'{path}: cannot write: {error.strerror}') from error
    try:
        with os.fdopen(handle, 'w', encoding='utf-8', newline='') as out:
            write(out)
        os.chmod(temporary, 0o644)
        os.replace(temporary, target)
    except OSError as error:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise AzimutError(f'{path}: cannot write: {error.strerror or error}') from error
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='python3 -m azimut_force_guide',
        description='Force-guide the AZIMUT-3 robot: offline tools and (with ROS 2) its nodes.',
    )
    commands = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    replay = commands.add_parser(
        'replay',
        help='run the force-guide pipeline over a candump log, one CSV row per sample',
        description="Run the paper's force-guide pipeline (README: The pipeline) over a "
        'candump -l log; one CSV row per complete sample, in log order.',
    )
    replay.add_argument('log', metavar='LOG', help='candump -l log of the AZIMUT-3 protocol')
    replay.add_argument(
        '--params-file',
        metavar='PARAMS.yaml',
        help='ROS 2 parameters file (values under force_guide or /**); default: built-in defaults',
    )
    replay.add_argument('--csv', metavar='OUT.csv', help="CSV output file, '-' for stdout")
    replay.add_argument('--dbc', metavar='FILE.dbc', help='DBC file (default: config/azimut3.dbc)')
    replay.add_argument('--quiet', action='store_true', help='no summary')
    replay.set_defaults(run=_replay)
    demo = commands.add_parser(
        'demo',
        help='the main job on its embedded default: a simulated trial with the real nodes',
        description='A simulated AZIMUT-3 on a virtual CAN bus, pushed along a course by a '
        'simulated user, with the CAN bridge and the force guide in the loop. Prints progress '
        'and a trial summary; writes plots (PNG) and a rosbag2 (MCAP) into a new folder.',
    )
    demo.add_argument(
        '--course',
        default='paper_fig12',
        help='course name or YAML (default: '
        "paper_fig12, the paper's Fig. 12; also straight_4m, s_bend)",
    )
    demo.add_argument('--out', default='out', help='folder for the trial folders (default: ./out)')
    demo.add_argument(
        '--processes',
        action='store_true',
        help='simulator, bridge and force guide as separate processes over a CAN bus',
    )
    demo.add_argument(
        '--bus-type',
        choices=('socketcan', 'udp_multicast'),
        default='socketcan',
        help="the bus of --processes: socketcan (default), or python-can's udp_multicast, "
        'which crosses processes on a machine without CAN',
    )
    demo.add_argument(
        '--can-interface',
        default=None,
        help='the channel of --processes: a SocketCAN interface (default vcan0) or a '
        "multicast group (default: a group of the run's own, 239.74.x.y, printed)",
    )
    demo.add_argument('--max-time', type=float, default=None, help='simulated time limit, s')
    demo.add_argument('--seed', type=int, default=0, help='noise seed (default 0)')
    demo.add_argument(
        '--params-file',
        action='append',
        metavar='PARAMS.yaml',
        help='extra ROS 2 parameters file for every node (repeatable)',
    )
    demo.add_argument('--quiet', action='store_true', help='no progress lines')
    demo.add_argument(
        '--startup-timeout',
        type=float,
        default=60.0,
        help='seconds the nodes may take to come up (default 60; more on an emulated machine)',
    )
    demo.add_argument(
        '--lockstep',
        action='store_true',
        help='the simulated robot waits for the answer to each sample and the nodes run on its '
        'clock: the same trial on any machine and at any load (one process only)',
    )
    demo.add_argument(
        '--domain-id',
        type=int,
        default=97,
        help="DDS domain of the demo's nodes (default 97: never a robot's)",
    )
    demo.set_defaults(run=_demo)
    analyze = commands.add_parser(
        'analyze',
        help="a recorded trial (rosbag2 or candump log) -> the paper's figures and numbers",
        description="Plots of the paper's figures 8-13 (PNG), summary.txt and metrics.json for a "
        "rosbag2 (the demo's, or ros2 bag record on the robot) or a candump -l log: estimate "
        'delay (cross-correlation) and RMS error against the handle sensor, torque-to-command '
        'delay, path, time and speed. What a missing topic prevents is left out and said.',
    )
    analyze.add_argument(
        'input', metavar='BAG_OR_LOG', help='rosbag2 folder (or its .mcap) or a candump log'
    )
    analyze.add_argument('--out', help='output folder (default: BAG_OR_LOG_analysis)')
    analyze.add_argument(
        '--params-file', help='pipeline parameters for a candump log (default: built-in)'
    )
    analyze.add_argument('--course', help='course to compare with (name or YAML)')
    analyze.add_argument(
        '--replay',
        action='store_true',
        help='a candump log: also run the pipeline on its samples and show its commands '
        'beside the ICR_COMMAND frames that were sent',
    )
    analyze.set_defaults(run=_analyze)
    params = commands.add_parser(
        'params-file',
        help="the robot's parameters file: every parameter, its unit, range and value",
        description='Print (or write) the parameters file config/azimut3.yaml is, from the '
        'declarations: shared parameters under /**, then each node.',
    )
    params.add_argument('--out', metavar='FILE', help='write it there instead of stdout')
    params.add_argument(
        '--markdown',
        action='store_true',
        help="the README's parameter tables instead (every node's parameters, with ranges)",
    )
    params.set_defaults(run=_params_file)
    sim = commands.add_parser(
        'sim',
        help='the simulated AZIMUT-3 on a virtual CAN bus (vcan0; a CAN device is refused)',
        description='Run the simulated robot on a CAN bus. Plain options or ROS arguments, e.g. '
        '--can-interface vcan0 --course s_bend, or --ros-args -p course:=s_bend.',
    )
    for option, name in _SIM_OPTIONS.items():
        sim.add_argument(option, metavar=name.upper(), help=f'parameter {name}')
    for name, text in (
        ('bridge', 'the CAN bridge node (ros2 run azimut_force_guide can_bridge)'),
        ('force-guide', 'the force-guide node (ros2 run azimut_force_guide force_guide)'),
        ('bringup', 'bridge + force guide in one process (ros2 run azimut_force_guide bringup)'),
    ):
        commands.add_parser(
            name,
            help=text,
            description=f'Run {text}. Everything after the command goes to ROS, e.g. '
            '--ros-args -p can_interface:=vcan0 --params-file config/azimut3.yaml',
        )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """
    Run one command; return the process exit code.

    0 ok, 1 bad input, 2 usage, 130 interrupted, 141 the output's reader went away (a pipe
    into ``head``: quietly, as a program that SIGPIPE ends).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in _NODE_COMMANDS and argv[1:2] not in (['-h'], ['--help']):
        return _run_node(argv[0], argv[1:])
    args = _parser().parse_args(argv)
    try:
        return args.run(args)
    except (OutputClosedError, BrokenPipeError):
        _stdout_to_devnull()
        return OutputClosedError.exit_code
    except AzimutError as error:
        print(f'error: {error}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


def _stdout_to_devnull() -> None:
    # Python flushes stdout at exit: into the closed pipe, that would be one more error.
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
