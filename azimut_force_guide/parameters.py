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
The ROS parameters of the package's nodes, described once, free of ROS.

Nodes turn each :class:`ParameterSpec` into a declaration with a ParameterDescriptor; the offline
replay reads the same names, types and ranges from a parameters file. One table, so the node and
the replay cannot disagree on what a valid file is.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
import math

from azimut_force_guide.core.geometry import (
    DEFAULT_CONTACT_OFFSET_M,
    DEFAULT_WHEEL_X_M,
    DEFAULT_WHEEL_Y_M,
    NUM_WHEELS,
    RobotGeometry,
)
from azimut_force_guide.core.params import MAX_FILTER_ORDER, PipelineParams
from azimut_force_guide.errors import ConfigError
from azimut_force_guide.guide.plausibility import PlausibilityLimits
from azimut_force_guide.guide.supervisor import SafetyLimits
from azimut_force_guide.sim.user import UserParams

__all__ = [
    'BRIDGE_PARAMETERS',
    'CAN_BRIDGE_NODE_NAME',
    'DOUBLE',
    'DOUBLE_ARRAY',
    'FORCE_GUIDE_NODE_NAME',
    'FORCE_GUIDE_PARAMETERS',
    'INTEGER',
    'OPTIONAL_STAGE_PARAMETERS',
    'PIPELINE_PARAMETERS',
    'ParameterSpec',
    'ROS_STANDARD_PARAMETERS',
    'SIMULATOR_NODE_NAME',
    'SIMULATOR_PARAMETERS',
    'STRING',
    'STRING_ARRAY',
    'SHARED_PARAMETER_NAMES',
    'check_value',
    'NODE_PARAMETERS',
    'ProfileSetting',
    'ROBOT_PROFILE',
    'robot_profile_notes',
    'robot_pipeline_params',
    'robot_profile_values',
    'robot_file_sections',
    'pipeline_params_from_values',
]

DOUBLE = 'double'
INTEGER = 'integer'
DOUBLE_ARRAY = 'double_array'
STRING = 'string'
STRING_ARRAY = 'string_array'
BOOL = 'bool'

FORCE_GUIDE_NODE_NAME = 'force_guide'
CAN_BRIDGE_NODE_NAME = 'can_bridge'
SIMULATOR_NODE_NAME = 'azimut3_sim'

# What several nodes declare: once under /** in a parameters file, so that no node can drift.
SHARED_PARAMETER_NAMES = frozenset(
    {
        'rate_hz',
        'max_wheel_speed_m_s',
        'wheel_x_m',
        'wheel_y_m',
        'wheel_contact_offset_m',
        'wheel_radius_m',
        'encoder_counts_per_rev',
        'steer_joint_names',
        'wheel_joint_names',
        'base_frame_id',
        'odom_frame_id',
        'diagnostics_period_s',
        'sample_loss_window',
        'max_sample_loss_fraction',
    }
)

# Declared by rclpy on every node; a parameters file may set them.
ROS_STANDARD_PARAMETERS = frozenset({'use_sim_time', 'start_type_description_service'})


@dataclass(frozen=True)
class ParameterSpec:
    """
    One ROS parameter: name, type, default, range and meaning.

    Attributes:
        name: ROS parameter name (units in the name).
        kind: DOUBLE, INTEGER, DOUBLE_ARRAY, STRING or BOOL.
        default: Default value.
        description: What it is, with its unit (shown by ``ros2 param describe``).
        minimum: Inclusive lower bound of a number (of every element for arrays), or None.
        maximum: Inclusive upper bound, or None.
        read_only: A change needs a restart (geometry, rates).
        length: Required length of an array parameter, or None.

    """

    name: str
    kind: str
    default: object
    description: str
    minimum: float | None = None
    maximum: float | None = None
    read_only: bool = False
    length: int | None = None


def _spec(name, kind, default, description, minimum=None, maximum=None, **kw) -> ParameterSpec:
    return ParameterSpec(name, kind, default, description, minimum, maximum, **kw)


PIPELINE_PARAMETERS: tuple[ParameterSpec, ...] = (
    _spec(
        'rate_hz',
        DOUBLE,
        100.0,
        'Control rate = robot sample rate, Hz; dt = 1 / rate_hz',
        1.0,
        1000.0,
        read_only=True,
    ),
    _spec(
        'torque_deadband_nm',
        DOUBLE,
        0.1,
        'Dead-zone half width on the DEA torques, N m (stage 1)',
        0.0,
        10.0,
    ),
    _spec(
        'filter_order',
        INTEGER,
        4,
        'Order of the Chebyshev type I torque low-pass (stage 2)',
        1,
        MAX_FILTER_ORDER,
    ),
    _spec(
        'filter_ripple_db',
        DOUBLE,
        0.5,
        'Pass-band ripple of the torque low-pass, dB (stage 2)',
        0.01,
        10.0,
    ),
    _spec(
        'filter_cutoff_hz',
        DOUBLE,
        5.0,
        'Pass-band edge of the torque low-pass, Hz; below rate_hz / 2 (stage 2)',
        0.01,
        500.0,
    ),
    _spec(
        'translational_mass_kg',
        DOUBLE,
        10.0,
        'Virtual mass M_t of the admittance, kg',
        0.1,
        1000.0,
    ),
    _spec(
        'translational_damping_n_s_per_m',
        DOUBLE,
        9.0,
        'Virtual translational damping D_t, N s/m',
        0.01,
        1000.0,
    ),
    _spec('rotational_inertia_kg_m2', DOUBLE, 5.0, 'Virtual yaw inertia J, kg m^2', 0.01, 1000.0),
    _spec(
        'rotational_damping_n_m_s_per_rad',
        DOUBLE,
        30.0,
        'Virtual yaw damping D_r, N m s/rad',
        0.01,
        1000.0,
    ),
    _spec(
        'min_icr_distance_m',
        DOUBLE,
        0.5,
        'Nearest allowed ICR on the y axis (Mode 1), m; AZIMUT-3 cannot go below about 0.364',
        0.01,
        1000.0,
    ),
    _spec(
        'max_wheel_speed_m_s',
        DOUBLE,
        0.5,
        'Speed of the fastest steering axis at velocity ratio 1, m/s: the scale of p in '
        'ICR_COMMAND, which the firmware keeps its own copy of (wheels reach 1.47)',
        0.001,
        1.47,
        read_only=True,
    ),
    _spec(
        'wheel_x_m',
        DOUBLE_ARRAY,
        list(DEFAULT_WHEEL_X_M),
        'x of the steering axes in base_link, m (front_left, rear_left, rear_right, front_right)',
        -5.0,
        5.0,
        read_only=True,
        length=NUM_WHEELS,
    ),
    _spec(
        'wheel_y_m',
        DOUBLE_ARRAY,
        list(DEFAULT_WHEEL_Y_M),
        'y of the steering axes in base_link, m (front_left, rear_left, rear_right, front_right)',
        -5.0,
        5.0,
        read_only=True,
        length=NUM_WHEELS,
    ),
    _spec(
        'wheel_contact_offset_m',
        DOUBLE_ARRAY,
        list(DEFAULT_CONTACT_OFFSET_M),
        'Signed offset of each wheel contact along n_i from its steering axis, m; non-zero',
        -1.0,
        1.0,
        read_only=True,
        length=NUM_WHEELS,
    ),
)

# The optional stages of issue 12 (all off by default: the paper's pipeline). One block, so
# that it can move with the rest of the declarations.
OPTIONAL_STAGE_PARAMETERS: tuple[ParameterSpec, ...] = (
    _spec(
        'filter_type',
        STRING,
        'chebyshev',
        "Torque low-pass: 'chebyshev' (the paper's, type I) or 'butterworth' (filter_cutoff_hz "
        'is then its -3 dB frequency; filter_ripple_db unused)',
    ),
    _spec(
        'torque_tare_samples',
        INTEGER,
        0,
        'Samples averaged at enable as the DEA offsets, subtracted afterwards; the input is held '
        'at zero meanwhile (0 = no tare)',
        0,
        1000,
    ),
    _spec(
        'torque_tare_limit_nm',
        DOUBLE,
        0.15,
        'Largest tare per wheel, N m (friction-sized: a hand at enable is not tared away)',
        0.0,
        10.0,
    ),
    _spec(
        'compensation_mass_min_kg',
        DOUBLE,
        0.0,
        'Inertia compensation: lightest plausible robot mass (the empty robot), kg; the '
        'admittance input gets + M_min a (0 with compensation_mass_max_kg 0 = off)',
        0.0,
        1000.0,
        read_only=True,
    ),
    _spec(
        'compensation_mass_max_kg',
        DOUBLE,
        0.0,
        'Heaviest plausible robot mass (with payload), kg: hands-off detection explains away the '
        'inertia of any mass in [min, max]',
        0.0,
        1000.0,
        read_only=True,
    ),
    _spec(
        'compensation_inertia_min_kg_m2',
        DOUBLE,
        0.0,
        'Inertia compensation: lightest plausible yaw inertia, kg m^2',
        0.0,
        1000.0,
        read_only=True,
    ),
    _spec(
        'compensation_inertia_max_kg_m2',
        DOUBLE,
        0.0,
        'Heaviest plausible yaw inertia, kg m^2 (0 with min 0 = no yaw compensation)',
        0.0,
        1000.0,
        read_only=True,
    ),
    _spec(
        'compensation_band_in_admittance',
        BOOL,
        False,
        "Feed the admittance the mass band's closest-to-zero wrench too (measured: hides pushes "
        'while the robot slows; not recommended)',
    ),
    _spec(
        'compensation_lag_s',
        DOUBLE,
        0.02,
        'First-order lag on the odometry accelerations, s: the DEA elastic lag less half a sample',
        0.0,
        1.0,
        read_only=True,
    ),
    _spec(
        'hands_off_force_n',
        DOUBLE,
        0.0,
        'Hands-off detection: compensated force below this ... N (0 = no detection)',
        0.0,
        100.0,
    ),
    _spec(
        'hands_off_torque_nm',
        DOUBLE,
        0.6,
        '... and torque below this, N m ...',
        0.0,
        100.0,
    ),
    _spec(
        'hands_off_time_s',
        DOUBLE,
        0.3,
        '... for this long, s: zero input and the hands-off dampings',
        0.0,
        10.0,
    ),
    _spec(
        'hands_on_force_n',
        DOUBLE,
        3.0,
        'A force above this, N (not below hands_off_force_n) ...',
        1e-6,
        100.0,
    ),
    _spec(
        'hands_on_torque_nm',
        DOUBLE,
        1.2,
        '... or a torque above this, N m ...',
        1e-6,
        100.0,
    ),
    _spec(
        'hands_on_time_s',
        DOUBLE,
        0.0,
        '... for this long, s, is a hand again',
        0.0,
        10.0,
    ),
    _spec(
        'hands_off_explained_rate',
        DOUBLE,
        1.0,
        'Rate of the hands-off time while only the inertia band makes the wrench quiet (1 = as '
        'fast; a light push while slowing looks like a payload)',
        0.0,
        1.0,
    ),
    _spec(
        'hands_off_lag_max_s',
        DOUBLE,
        0.0,
        'Hands-off detection also explains away inertia delayed by this DEA lag, s (0 = only '
        'compensation_lag_s)',
        0.0,
        1.0,
    ),
    _spec(
        'hands_off_yaw_reading_nm_s_per_rad',
        DOUBLE,
        0.0,
        'Hands-off detection explains away a torque reading of up to this times the yaw rate, '
        'in its direction (the tyres of a yawing robot), N m s/rad (0 = not)',
        0.0,
        1000.0,
    ),
    _spec(
        'hands_off_damping_n_s_per_m',
        DOUBLE,
        90.0,
        'Translational damping while the handle is free, N s/m',
        0.01,
        10000.0,
    ),
    _spec(
        'hands_off_rotational_damping_n_m_s_per_rad',
        DOUBLE,
        90.0,
        'Yaw damping while the handle is free, N m s/rad',
        0.01,
        10000.0,
    ),
    _spec(
        'hands_off_deceleration_m_s2',
        DOUBLE,
        0.0,
        'Largest deceleration while the handle is free, m/s^2 (0 = as the damping gives)',
        0.0,
        10.0,
    ),
)

PIPELINE_PARAMETERS = PIPELINE_PARAMETERS + OPTIONAL_STAGE_PARAMETERS

_GEOMETRY_SPECS = tuple(s for s in PIPELINE_PARAMETERS if s.kind == DOUBLE_ARRAY)
_RATE_SPEC = PIPELINE_PARAMETERS[0]

WHEEL_NAME_ORDER = 'front_left, rear_left, rear_right, front_right'

BRIDGE_PARAMETERS: tuple[ParameterSpec, ...] = (
    _spec(
        'can_interface',
        STRING,
        'can0',
        'CAN channel: SocketCAN interface name (can0, vcan0) or virtual bus name',
        read_only=True,
    ),
    _spec(
        'can_bus_type',
        STRING,
        'socketcan',
        "python-can interface type: 'socketcan' on the robot, 'virtual' in-process",
        read_only=True,
    ),
    _spec(
        'dbc_file',
        STRING,
        '',
        "DBC describing the protocol; '' for the installed config/azimut3.dbc",
        read_only=True,
    ),
    _spec(
        'receive_buffer_bytes',
        INTEGER,
        32 * 1024 * 1024,
        'Socket receive buffer, bytes (SO_RCVBUFFORCE; small buffers lose frames under load)',
        0,
        1 << 30,
        read_only=True,
    ),
    _spec(
        'command_timeout_s',
        DOUBLE,
        0.05,
        'A command answers a sample read less than this ago; no command for this long -> '
        "stop commands. Under 10 sample periods (the firmware's 100 ms watchdog at 100 Hz), "
        'so that the bridge stops the robot first, s',
        0.005,
        1.0,
        read_only=True,
    ),
    _spec(
        'command_rate_hz',
        DOUBLE,
        100.0,
        'Rate of the stop commands the bridge sends on its own (timeout, e-stop), Hz',
        1.0,
        1000.0,
        read_only=True,
    ),
    _RATE_SPEC,
    _spec(
        'wheel_radius_m',
        DOUBLE,
        0.0762,
        'Wheel radius, m: wheel speed (m/s on CAN) -> wheel joint velocity (rad/s)',
        0.01,
        1.0,
        read_only=True,
    ),
    _spec(
        'encoder_counts_per_rev',
        INTEGER,
        60000,
        'Wheel encoder counts per wheel revolution',
        1,
        1 << 30,
        read_only=True,
    ),
    _spec(
        'steer_joint_names',
        STRING_ARRAY,
        [f'{w}_steer_joint' for w in ('front_left', 'rear_left', 'rear_right', 'front_right')],
        f'JointState names of the steering joints ({WHEEL_NAME_ORDER})',
        read_only=True,
        length=NUM_WHEELS,
    ),
    _spec(
        'wheel_joint_names',
        STRING_ARRAY,
        [f'{w}_wheel_joint' for w in ('front_left', 'rear_left', 'rear_right', 'front_right')],
        f'JointState names of the wheel joints ({WHEEL_NAME_ORDER})',
        read_only=True,
        length=NUM_WHEELS,
    ),
    _spec(
        'odom_frame_id', STRING, 'odom', 'Frame of the integrated odometry pose', read_only=True
    ),
    _spec('base_frame_id', STRING, 'base_link', 'Robot body frame (REP-103)', read_only=True),
    _spec('node_id', INTEGER, 16, 'Our source id in ESTOP frames', 0, 255, read_only=True),
    _spec(
        'estop_release_s',
        DOUBLE,
        0.5,
        'A latched e-stop can be reset only when no latched ESTOP frame came for this long, s',
        0.05,
        60.0,
        read_only=True,
    ),
    _spec(
        'diagnostics_period_s',
        DOUBLE,
        1.0,
        'Period of /diagnostics, s',
        0.05,
        60.0,
        read_only=True,
    ),
    _spec(
        'sample_loss_window',
        INTEGER,
        100,
        'Samples over which lost samples are counted (the bridge: counter gaps on the bus; '
        'the guide: gaps in the stamps it gets)',
        10,
        10000,
        read_only=True,
    ),
    _spec(
        'max_sample_loss_fraction',
        DOUBLE,
        0.05,
        'More samples lost than this fraction of the window holds the robot (a fault)',
        0.0,
        0.5,
        read_only=True,
    ),
    _spec(
        'foreign_command_hold_s',
        DOUBLE,
        1.0,
        'An ICR_COMMAND from another node (a second master) holds the robot this long, s',
        0.1,
        60.0,
        read_only=True,
    ),
    _spec(
        'autostart',
        BOOL,
        True,
        'Configure and activate the (lifecycle) node at start; false: wait for a lifecycle '
        'manager or `ros2 lifecycle set`',
        read_only=True,
    ),
) + _GEOMETRY_SPECS


def _named(specs: tuple[ParameterSpec, ...], name: str) -> ParameterSpec:
    return next(spec for spec in specs if spec.name == name)


_STEER_NAMES_SPEC = _named(BRIDGE_PARAMETERS, 'steer_joint_names')
_LOSS_SPECS = tuple(
    _named(BRIDGE_PARAMETERS, name) for name in ('sample_loss_window', 'max_sample_loss_fraction')
)
_SAFETY = SafetyLimits()
_PLAUSIBLE = PlausibilityLimits()
_BASE_FRAME_SPEC = _named(BRIDGE_PARAMETERS, 'base_frame_id')
_DIAGNOSTICS_SPEC = _named(BRIDGE_PARAMETERS, 'diagnostics_period_s')

FORCE_GUIDE_PARAMETERS: tuple[ParameterSpec, ...] = PIPELINE_PARAMETERS + (
    _spec(
        'auto_enable',
        BOOL,
        False,
        'Start enabled (true) or disabled until ~/enable (false, the safe default)',
        read_only=True,
    ),
    _spec(
        'input_timeout_s',
        DOUBLE,
        _SAFETY.input_timeout_s,
        'No complete sample for this long is a fault (stale input), s',
        0.001,
        5.0,
        read_only=True,
    ),
    _spec(
        'rate_tolerance',
        DOUBLE,
        _SAFETY.rate_tolerance,
        'Relative deviation of the measured sample rate from rate_hz that is a fault',
        0.01,
        0.5,
        read_only=True,
    ),
    _spec(
        'rate_window_samples',
        INTEGER,
        _SAFETY.rate_window_samples,
        'Samples over which the sample rate is measured; a re-enable after a fault needs '
        'this many samples since it',
        2,
        10000,
        read_only=True,
    ),
    *_LOSS_SPECS,
    _spec(
        'max_dea_torque_nm',
        DOUBLE,
        _PLAUSIBLE.max_dea_torque_nm,
        'Largest |DEA torque| a wheel can put on its steering axis; beyond is a broken '
        'reading (a fault). Default: the tyre friction limit of the heaviest robot '
        '(0.8 x 69 kg x g / 4 at the 0.0875 m contact offset: 11.8 N m) plus the patch '
        'scrub torque (1.2 N m), with margin; the wire carries up to 32.767, N m',
        0.1,
        32.767,
        read_only=True,
    ),
    _spec(
        'steer_limit_rad',
        DOUBLE,
        _PLAUSIBLE.steer_limit_rad,
        'Mechanical steering range about forward (+-), rad',
        0.1,
        math.pi,
        read_only=True,
    ),
    _spec(
        'steer_margin_rad',
        DOUBLE,
        _PLAUSIBLE.steer_margin_rad,
        'A steer angle beyond steer_limit_rad by more than this is a broken reading, rad',
        0.0,
        0.5,
        read_only=True,
    ),
    _spec(
        'max_torque_rate_nm_s',
        DOUBLE,
        _PLAUSIBLE.max_torque_rate_nm_s,
        'Fastest change of a DEA torque (5 N m per 10 ms sample: a third of the range; the '
        'elastic element cannot change faster); faster is a broken reading, N m/s',
        1.0,
        100000.0,
        read_only=True,
    ),
    _spec(
        'max_steer_rate_rad_s',
        DOUBLE,
        _PLAUSIBLE.max_steer_rate_rad_s,
        'Fastest change of a steer angle (several times the steering servo rate limit); '
        'faster is a broken reading, rad/s',
        0.1,
        1000.0,
        read_only=True,
    ),
    _spec(
        'stuck_samples',
        INTEGER,
        _PLAUSIBLE.stuck_samples,
        'A DEA torque reading bit-for-bit unchanged this many samples in a row is a stuck '
        'sensor (a live load cell moves by an LSB far more often); 0: no check',
        0,
        100000,
        read_only=True,
    ),
    _spec(
        'use_handle_contact',
        BOOL,
        False,
        'The robot has a handle switch: take handle_contact (std_msgs/Bool) as the hands-off '
        'detection (it then decides alone); a reading older than handle_contact_timeout_s is '
        'hands off',
        read_only=True,
    ),
    _spec(
        'handle_contact_timeout_s',
        DOUBLE,
        0.1,
        'A handle_contact reading older than this counts as hands off (the robot brakes), s',
        0.01,
        5.0,
        read_only=True,
    ),
    _DIAGNOSTICS_SPEC,
    _STEER_NAMES_SPEC,
    _named(BRIDGE_PARAMETERS, 'wheel_joint_names'),
    _named(BRIDGE_PARAMETERS, 'wheel_radius_m'),
    _BASE_FRAME_SPEC,
)

_GEOMETRY_NAMES = ('wheel_x_m', 'wheel_y_m', 'wheel_contact_offset_m')


def _number(value: object, integer: bool) -> bool:
    if isinstance(value, bool):
        return False
    return isinstance(value, int) if integer else isinstance(value, float)


def check_value(spec: ParameterSpec, value: object) -> object:
    """
    Check a value against a spec and return it in the spec's type.

    Types are ROS 2's: an integer is not a double (a parameters file must say ``100.0``, as
    rclpy demands, so a file means the same to a node and to the replay), and a bool is never
    a number.

    Raises:
        ConfigError: Wrong type, wrong length or out of range, with the expected form.

    """
    if spec.kind in (DOUBLE, INTEGER):
        if not _number(value, spec.kind == INTEGER):
            hint = ' (write it with a decimal point)' if _number(value, True) else ''
            raise ConfigError(spec.name, f'expected {spec.kind}, got {_describe(value)}{hint}')
        try:
            checked = int(value) if spec.kind == INTEGER else float(value)
        except OverflowError:
            raise ConfigError(spec.name, f'{value} is far outside the allowed range') from None
        _check_range(spec, checked)
        return checked
    if spec.kind == DOUBLE_ARRAY:
        if not isinstance(value, (list, tuple)) or not all(_number(v, False) for v in value):
            raise ConfigError(
                spec.name,
                f'expected a list of doubles (with decimal points), got {_describe(value)}',
            )
        if spec.length is not None and len(value) != spec.length:
            raise ConfigError(
                spec.name, f'expected {spec.length} values, got {len(value)}: {list(value)}'
            )
        try:
            checked = [float(v) for v in value]
        except OverflowError:
            raise ConfigError(spec.name, 'a value is far outside the allowed range') from None
        for element in checked:
            _check_range(spec, element)
        return checked
    if spec.kind == STRING_ARRAY:
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ConfigError(spec.name, f'expected a list of strings, got {_describe(value)}')
        if spec.length is not None and len(value) != spec.length:
            raise ConfigError(spec.name, f'expected {spec.length} names, got {len(value)}')
        return list(value)
    if spec.kind == STRING:
        if not isinstance(value, str):
            raise ConfigError(spec.name, f'expected string, got {_describe(value)}')
        return value
    if not isinstance(value, bool):
        raise ConfigError(spec.name, f'expected bool, got {_describe(value)}')
    return value


def _check_range(spec: ParameterSpec, value: float) -> None:
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(spec.name, f'must be finite, got {value}')
    if (spec.minimum is not None and value < spec.minimum) or (
        spec.maximum is not None and value > spec.maximum
    ):
        raise ConfigError(
            spec.name, f'{value} is outside the allowed range [{spec.minimum}, {spec.maximum}]'
        )


def _describe(value: object) -> str:
    kind = {bool: 'bool', int: 'integer', float: 'double', str: 'string', list: 'list'}.get(
        type(value), type(value).__name__
    )
    return f'{kind} {value!r}'


def pipeline_params_from_values(values: Mapping[str, object]) -> PipelineParams:
    """
    Build validated PipelineParams from parameter values (missing names take defaults).

    Args:
        values: Parameter name -> value, as checked by :func:`check_value`.

    Raises:
        ConfigError: A value or a cross-parameter check fails.

    """
    merged = {spec.name: spec.default for spec in PIPELINE_PARAMETERS}
    merged.update({k: v for k, v in values.items() if k in merged})
    geometry = RobotGeometry(*(tuple(merged.pop(name)) for name in _GEOMETRY_NAMES))
    return PipelineParams(geometry=geometry, **merged)


# The simulated robot (python3 -m azimut_force_guide sim): everything is fixed when it starts.
SIMULATOR_PARAMETERS: tuple[ParameterSpec, ...] = (
    _named(BRIDGE_PARAMETERS, 'can_interface'),
    _named(BRIDGE_PARAMETERS, 'can_bus_type'),
    _spec(
        'course',
        STRING,
        'paper_fig12',
        'Course the simulated user follows: a name under config/courses/ or a YAML path',
        read_only=True,
    ),
    _spec('seed', INTEGER, 0, 'Seed of the sensor and user noise', 0, 2**31 - 1, read_only=True),
    _RATE_SPEC,
    _named(PIPELINE_PARAMETERS, 'max_wheel_speed_m_s'),
    _spec(
        'watchdog_s',
        DOUBLE,
        0.1,
        "Firmware's command watchdog: no ICR_COMMAND for this long -> brake and fault, s",
        0.01,
        10.0,
        read_only=True,
    ),
    _spec(
        'user_start_s',
        DOUBLE,
        1.0,
        'The simulated user starts pushing this long after the robot starts, s',
        0.0,
        60.0,
        read_only=True,
    ),
    _spec(
        'user_cruise_speed_m_s',
        DOUBLE,
        UserParams().cruise_speed_m_s,
        "The simulated user's walking pace on straight stretches, m/s (0.18: the paper's "
        'users, 0.15 m/s on their course)',
        0.05,
        1.0,
        read_only=True,
    ),
    _spec(
        'user_release_at_s',
        DOUBLE,
        0.0,
        'The simulated user lets go of the handle this long after starting to push, s (0: '
        'only at the goal)',
        0.0,
        3600.0,
        read_only=True,
    ),
    _spec(
        'user_release_for_s',
        DOUBLE,
        3.0,
        '... and takes it again after this long, s',
        0.1,
        3600.0,
        read_only=True,
    ),
    _spec(
        'max_time_s',
        DOUBLE,
        180.0,
        'The trial ends after this much simulated time if the goal is not reached, s',
        0.1,
        3600.0,
        read_only=True,
    ),
    _spec(
        'exit_when_done',
        BOOL,
        True,
        'Stop the process when the trial is over (goal reached and at rest, or time limit)',
        read_only=True,
    ),
    _spec(
        'guide_enable_service',
        STRING,
        '/force_guide/enable',
        'At the goal the simulated user lets go and switches guidance off through this '
        "std_srvs/SetBool service ('' = never)",
        read_only=True,
    ),
    _spec(
        'world_frame_id',
        STRING,
        'world',
        'Frame of the ground-truth pose and of the course',
        read_only=True,
    ),
)


# Every node of the package and the parameters it declares.
NODE_PARAMETERS: dict[str, tuple[ParameterSpec, ...]] = {
    CAN_BRIDGE_NODE_NAME: BRIDGE_PARAMETERS,
    FORCE_GUIDE_NODE_NAME: FORCE_GUIDE_PARAMETERS,
    SIMULATOR_NODE_NAME: SIMULATOR_PARAMETERS,
}


@dataclass(frozen=True)
class ProfileSetting:
    """A value of the robot's configuration and the measurement that supports it."""

    value: object
    why: str


# The robot's configuration where it differs from the declared defaults (the defaults are the
# paper's pipeline, which the offline replay keeps). bench/control_quality.py measures it
# against the paper's pipeline on twelve plant variants (bench/README.md, section 5): the
# paper's pipeline closes the loop through the robot's own inertia (the DEAs sense
# F_user - M a) with the Chebyshev's 86-107 ms delay and oscillates at 3-4 Hz on plain
# per-wheel velocity loops; these stages take the inertia out and the delay down.
ROBOT_PROFILE: dict[str, ProfileSetting] = {
    'torque_deadband_nm': ProfileSetting(0.01, 'the tare removes the offsets'),
    'torque_tare_samples': ProfileSetting(20, '0.2 s at enable, hands off'),
    'filter_type': ProfileSetting('butterworth', 'about 20 ms of delay at 12 Hz'),
    'filter_order': ProfileSetting(2, 'with filter_type butterworth'),
    'filter_cutoff_hz': ProfileSetting(12.0, 'with filter_type butterworth'),
    'translational_mass_kg': ProfileSetting(
        30.0, 'gain margin >= 1.25 on 11 of 12 plants with 0-34 kg of payload left in the loop'
    ),
    'translational_damping_n_s_per_m': ProfileSetting(
        30.0, "4.5 N at 0.15 m/s, the paper users' effort"
    ),
    'rotational_inertia_kg_m2': ProfileSetting(2.0, 'with the yaw inertia compensation'),
    'compensation_mass_min_kg': ProfileSetting(
        35.0, 'the empty robot: never above the true mass, so a payload feels heavier'
    ),
    'compensation_mass_max_kg': ProfileSetting(69.0, "with the paper's 34 kg payload"),
    'compensation_inertia_min_kg_m2': ProfileSetting(1.2, 'the empty robot'),
    'compensation_inertia_max_kg_m2': ProfileSetting(2.4, 'with the payload on the deck'),
    'compensation_lag_s': ProfileSetting(
        0.02, "MEASURE IT on the robot: the DEAs' step response lag less half a sample"
    ),
    'hands_off_force_n': ProfileSetting(1.5, 'hands off: below 1.5 N and 0.6 N m for 0.3 s'),
    'hands_off_torque_nm': ProfileSetting(0.6, 'see hands_off_force_n'),
    'hands_off_time_s': ProfileSetting(0.3, 'see hands_off_force_n'),
    'hands_on_force_n': ProfileSetting(2.5, 'hands on: above 2.5 N or 0.9 N m for 0.25 s'),
    'hands_on_torque_nm': ProfileSetting(0.9, 'see hands_on_force_n'),
    'hands_on_time_s': ProfileSetting(0.25, 'see hands_on_force_n'),
    'hands_off_explained_rate': ProfileSetting(
        0.5, 'quiet only thanks to the mass band: the timer runs at half rate'
    ),
    'hands_off_lag_max_s': ProfileSetting(0.1, 'tolerates any DEA lag in 0.02-0.1 s'),
    'hands_off_yaw_reading_nm_s_per_rad': ProfileSetting(
        30.0, "the twist a yawing robot's tyres read"
    ),
    'hands_off_damping_n_s_per_m': ProfileSetting(300.0, 'hands off: zero input, brake'),
    'hands_off_rotational_damping_n_m_s_per_rad': ProfileSetting(90.0, 'hands off: brake'),
    'hands_off_deceleration_m_s2': ProfileSetting(0.3, 'a braking a person walks along with'),
}


def robot_profile_values() -> dict[str, object]:
    """Give name -> value of the robot's configuration."""
    return {name: setting.value for name, setting in ROBOT_PROFILE.items()}


def robot_pipeline_params() -> PipelineParams:
    """Give the pipeline parameters of the robot's configuration (config/azimut3.yaml's)."""
    return pipeline_params_from_values(robot_profile_values())


def robot_profile_notes() -> dict[str, str]:
    """Give name -> why, for the robot's configuration."""
    return {name: setting.why for name, setting in ROBOT_PROFILE.items()}


def robot_file_sections() -> dict[str, tuple[ParameterSpec, ...]]:
    """
    Lay out the robot's parameters file: shared parameters once under /**, then each node's.

    The simulator is not a node of the robot: its own parameters are left out, the shared
    ones reach it from /** all the same.
    """
    shared: dict[str, ParameterSpec] = {}
    own: dict[str, tuple[ParameterSpec, ...]] = {}
    for node in (CAN_BRIDGE_NODE_NAME, FORCE_GUIDE_NODE_NAME):
        specs = NODE_PARAMETERS[node]
        shared.update({s.name: s for s in specs if s.name in SHARED_PARAMETER_NAMES})
        own[node] = tuple(s for s in specs if s.name not in SHARED_PARAMETER_NAMES)
    # /**/name: the node in any namespace (a launch file's namespace:=...).
    return {'/**': tuple(shared.values()), **{f'/**/{node}': specs for node, specs in own.items()}}
