"""The ROS parameters of the package's nodes, described once, free of ROS.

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
    'check_value',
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

# Declared by rclpy on every node; a parameters file may set them.
ROS_STANDARD_PARAMETERS = frozenset({'use_sim_time', 'start_type_description_service'})


@dataclass(frozen=True)
class ParameterSpec:
    """One ROS parameter: name, type, default, range and meaning.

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
        'Speed of the fastest steering axis at velocity ratio 1, m/s (wheels reach 1.47)',
        0.001,
        1.47,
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
    ),
    _spec(
        'compensation_mass_max_kg',
        DOUBLE,
        0.0,
        'Heaviest plausible robot mass (with payload), kg: hands-off detection explains away the '
        'inertia of any mass in [min, max]',
        0.0,
        1000.0,
    ),
    _spec(
        'compensation_inertia_min_kg_m2',
        DOUBLE,
        0.0,
        'Inertia compensation: lightest plausible yaw inertia, kg m^2',
        0.0,
        1000.0,
    ),
    _spec(
        'compensation_inertia_max_kg_m2',
        DOUBLE,
        0.0,
        'Heaviest plausible yaw inertia, kg m^2 (0 with min 0 = no yaw compensation)',
        0.0,
        1000.0,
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
        0.1,
        'No command for this long -> stop commands (enable=0) are sent instead, s',
        0.005,
        2.0,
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
    ),
    _spec('diagnostics_period_s', DOUBLE, 1.0, 'Period of /diagnostics, s', 0.05, 60.0),
) + _GEOMETRY_SPECS

_STEER_NAMES_SPEC = next(s for s in BRIDGE_PARAMETERS if s.name == 'steer_joint_names')
# The inertia compensation reads the wheel speeds the bridge publishes as wheel joint rates.
_WHEEL_NAMES_SPEC = next(s for s in BRIDGE_PARAMETERS if s.name == 'wheel_joint_names')
_WHEEL_RADIUS_SPEC = next(s for s in BRIDGE_PARAMETERS if s.name == 'wheel_radius_m')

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
        0.05,
        'No complete sample for this long is a fault (stale input), s',
        0.001,
        5.0,
    ),
    _spec(
        'rate_tolerance',
        DOUBLE,
        0.3,
        'Relative deviation of the measured sample rate from rate_hz that is a fault',
        0.01,
        10.0,
    ),
    _spec(
        'rate_window_samples',
        INTEGER,
        50,
        'Samples over which the sample rate is measured',
        2,
        10000,
    ),
    _spec('diagnostics_period_s', DOUBLE, 1.0, 'Period of /diagnostics, s', 0.05, 60.0),
    _STEER_NAMES_SPEC,
    _WHEEL_NAMES_SPEC,
    _WHEEL_RADIUS_SPEC,
)

_GEOMETRY_NAMES = ('wheel_x_m', 'wheel_y_m', 'wheel_contact_offset_m')


def _number(value: object, integer: bool) -> bool:
    if isinstance(value, bool):
        return False
    return isinstance(value, int) if integer else isinstance(value, (int, float))


def check_value(spec: ParameterSpec, value: object) -> object:
    """Check a value against a spec and return it in the spec's type.

    An integer is accepted for a double (widening loses nothing), never the reverse; a bool is
    never a number.

    Raises:
        ConfigError: Wrong type, wrong length or out of range, with the expected form.
    """
    if spec.kind in (DOUBLE, INTEGER):
        if not _number(value, spec.kind == INTEGER):
            raise ConfigError(spec.name, f'expected {spec.kind}, got {_describe(value)}')
        try:
            checked = int(value) if spec.kind == INTEGER else float(value)
        except OverflowError:
            raise ConfigError(spec.name, f'{value} is far outside the allowed range') from None
        _check_range(spec, checked)
        return checked
    if spec.kind == DOUBLE_ARRAY:
        if not isinstance(value, (list, tuple)) or not all(_number(v, False) for v in value):
            raise ConfigError(spec.name, f'expected a list of doubles, got {_describe(value)}')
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
    """Build validated PipelineParams from parameter values (missing names take defaults).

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
    _spec(
        'can_interface',
        STRING,
        'vcan0',
        'CAN channel the simulated robot is on: SocketCAN interface or virtual bus name',
        read_only=True,
    ),
    _spec(
        'can_bus_type',
        STRING,
        'socketcan',
        "python-can interface type: 'socketcan' (vcan0), 'virtual' in-process",
        read_only=True,
    ),
    _spec(
        'course',
        STRING,
        'paper_fig12',
        'Course the simulated user follows: a name under config/courses/ or a YAML path',
        read_only=True,
    ),
    _spec('seed', INTEGER, 0, 'Seed of the sensor and user noise', 0, 2**31 - 1, read_only=True),
    _spec(
        'rate_hz',
        DOUBLE,
        100.0,
        "The robot's sample rate (frames of every kind per second), Hz",
        1.0,
        1000.0,
        read_only=True,
    ),
    _spec(
        'max_wheel_speed_m_s',
        DOUBLE,
        0.5,
        "Firmware's wheel speed at velocity ratio 1 (must match the force guide's), m/s",
        0.01,
        5.0,
        read_only=True,
    ),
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
