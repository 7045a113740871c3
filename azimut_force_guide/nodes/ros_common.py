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

"""What the nodes share: parameter declaration from the one parameter table, stamps, main()."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
import gc
import math
import signal
import threading

from azimut_force_guide.errors import AzimutError, ConfigError
from azimut_force_guide.parameter_fields import (
    BOOL,
    check_value,
    DOUBLE,
    DOUBLE_ARRAY,
    INTEGER,
    ParameterSpec,
    STRING,
    STRING_ARRAY,
)
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

__all__ = [
    'CONTROL_QOS',
    'LATCHED_QOS',
    'Periodic',
    'SAMPLE_QOS',
    'declare_validated',
    'descriptor_for',
    'freeze_heap',
    'publish_when_heard',
    'run_node',
    'validating_callback',
]

# Commands: reliable keep-last 1, so a subscriber that falls behind acts on the newest command,
# never an old one.
CONTROL_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
# Samples: the force guide's filter and admittance must see every sample (skipping one
# distorts both), so a burst after a scheduling stall is worked off rather than dropped: one
# second of samples at 100 Hz, on the publisher (a reliable writer overwrites what it keeps no
# longer) and on the guide's subscription. The bridge refuses a command whose sample it read
# more than command_timeout_s ago, so working off a backlog never drives the robot; recorders
# miss nothing.
SAMPLE_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
# State that a late joiner must see at once (e-stop, robot fault).
LATCHED_QOS = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)

# How long one executor wait may last before the loop looks at the stop request.
_SPIN_PERIOD_S = 0.1

_TYPES = {
    DOUBLE: ParameterType.PARAMETER_DOUBLE,
    INTEGER: ParameterType.PARAMETER_INTEGER,
    DOUBLE_ARRAY: ParameterType.PARAMETER_DOUBLE_ARRAY,
    STRING: ParameterType.PARAMETER_STRING,
    STRING_ARRAY: ParameterType.PARAMETER_STRING_ARRAY,
    BOOL: ParameterType.PARAMETER_BOOL,
}


def publish_when_heard(publisher, make_message: Callable[[], object]) -> bool:
    """
    Publish a volatile observer message only when someone subscribes (say, ros2 bag record).

    Making and serialising a message costs the bus thread tens of microseconds per topic and
    sample; a volatile topic with no matched subscription delivers it to nobody. (Latched
    topics always publish: a late joiner must get the last value.)

    Returns:
        Whether it was published.

    """
    if publisher.get_subscription_count() == 0:
        return False
    publisher.publish(make_message())
    return True


def descriptor_for(spec: ParameterSpec) -> ParameterDescriptor:
    """Describe a spec as `ros2 param describe` shows it (unit in the text)."""
    descriptor = ParameterDescriptor(
        name=spec.name,
        type=_TYPES[spec.kind],
        description=spec.description,
        read_only=spec.read_only,
    )
    if spec.kind == DOUBLE and spec.minimum is not None:
        descriptor.floating_point_range = [
            FloatingPointRange(from_value=float(spec.minimum), to_value=float(spec.maximum))
        ]
    elif spec.kind == INTEGER and spec.minimum is not None:
        descriptor.integer_range = [
            IntegerRange(from_value=int(spec.minimum), to_value=int(spec.maximum), step=1)
        ]
    elif spec.minimum is not None:
        descriptor.additional_constraints = f'each value in [{spec.minimum}, {spec.maximum}]' + (
            f', exactly {spec.length} values' if spec.length else ''
        )
    elif spec.choices is not None:
        descriptor.additional_constraints = 'one of ' + ', '.join(spec.choices)
    return descriptor


def validating_callback(
    specs: Sequence[ParameterSpec],
    current: Callable[[], dict[str, object]],
    cross_check: Callable[[dict[str, object]], None] | None = None,
) -> Callable[[list[Parameter]], SetParametersResult]:
    """
    Make an on-set-parameters callback: each value against its spec, then the whole set.

    Register it before declaring, so that initial values (from a params file) pass the same
    checks as a later change. A rejected change leaves every parameter as it was and says why.

    Args:
        specs: The node's parameter specs.
        current: Returns the node's values in force (name -> value), or None while the
            parameters are being declared: rclpy declares them one at a time, so the whole set
            is checked once they all are (see :func:`declare_validated`).
        cross_check: Raises ConfigError when the merged values do not fit together.

    """
    by_name = {spec.name: spec for spec in specs}

    def callback(parameters: list[Parameter]) -> SetParametersResult:
        values = current()
        try:
            merged = dict(values or {})
            for parameter in parameters:
                spec = by_name.get(parameter.name)
                if spec is None:
                    continue  # use_sim_time and friends
                merged[parameter.name] = check_value(spec, parameter.value)
            if cross_check is not None and values is not None:
                cross_check(merged)
        except ConfigError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    return callback


def declare_validated(
    node: Node,
    specs: Iterable[ParameterSpec],
    cross_check: Callable[[dict[str, object]], None] | None = None,
) -> dict[str, object]:
    """
    Declare every spec once with its descriptor, validated by one on-set callback.

    The callback is registered before declaring, so values from a params file or ``-p`` pass
    the same checks as a later ``ros2 param set``; the cross-check runs on the whole set once
    every parameter is declared.

    Returns:
        name -> value in force. The node keeps it current in its post-set callback.

    Raises:
        ConfigError: A value is out of range or of the wrong type (an integer for a double:
            ROS 2 reads ``100`` as an integer, write ``100.0``), or the set fails the
            cross-check.

    """
    specs = list(specs)
    values: dict[str, object] = {}
    declared = False
    node.add_on_set_parameters_callback(
        validating_callback(specs, lambda: values if declared else None, cross_check)
    )
    try:
        parameters = node.declare_parameters(
            '', [(spec.name, spec.default, descriptor_for(spec)) for spec in specs]
        )
    except (InvalidParameterTypeException, InvalidParameterValueException) as error:
        raise ConfigError('', f'{node.get_name()}: {error}') from error
    values.update({parameter.name: parameter.value for parameter in parameters})
    if cross_check is not None:
        cross_check(values)
    declared = True
    return values


class Periodic:
    """
    Says when something done on another's tick is due: at the first tick, then once a period.

    For what the bus thread's tick does in bringup instead of an executor timer (/diagnostics).

    Args:
        period_s: The period, s, on the clock of the ticks.

    """

    def __init__(self, period_s: float) -> None:
        self._period_s = period_s
        self._due_s = -math.inf

    def due(self, now_s: float) -> bool:
        """Tell whether it is due at now_s; if so, the next time is a period from now."""
        if now_s < self._due_s:
            return False
        self._due_s = now_s + self._period_s
        return True


def freeze_heap() -> None:
    """
    Put everything made so far out of the cyclic garbage collector's way (``gc.freeze``).

    What start-up made (numpy, scipy, rclpy, cantools, the nodes) lives as long as the process,
    and a full collection scans all of it with the GIL held: 40-65 ms during which the bus
    thread answers nothing (measured on the 2-core VM with the bringup at 1 kHz), longer than
    the 50 ms command timeout. Everything made later is still collected, and a full collection
    then scans only that.
    """
    gc.collect()
    gc.freeze()


def run_node(make: Callable[[], Node | list[Node]], args: Sequence[str] | None = None) -> int:
    """
    Init rclpy, build the node(s), spin them on one executor until Ctrl-C or SIGTERM.

    Once the nodes are built the heap is frozen (:func:`freeze_heap`).

    rclpy's own signal handlers would shut the context down at once, under the feet of threads
    that still publish (the bridge's receive thread) and before the bridge's last stop command.
    So the signals only ask the spin loop to end; then each node's ``close()`` (if it has one)
    runs while everything is still up (the bridge sends its stop and joins its thread), the
    nodes are destroyed, and only then the context is shut down.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    previous = {
        number: signal.signal(number, lambda *_: stop.set())
        for number in (signal.SIGINT, signal.SIGTERM)
    }
    nodes: list[Node] = []
    status = 0
    try:
        made = make()
        nodes = made if isinstance(made, list) else [made]
        freeze_heap()
        executor = SingleThreadedExecutor()
        for node in nodes:
            executor.add_node(node)
        # A bounded wait: the signal handler runs between two waits (at most 0.1 s late).
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=_SPIN_PERIOD_S)
    except ExternalShutdownException:
        pass  # a node shut the context down itself (the simulator when its trial is over)
    except AzimutError as error:
        print(f'error: {error}', flush=True)
        status = 1
    finally:
        for node in nodes:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            node.destroy_node()
        for number, handler in previous.items():
            signal.signal(number, handler)
        rclpy.try_shutdown()
    return status
