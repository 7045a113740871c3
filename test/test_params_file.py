"""Reading ROS 2 parameters files without ROS: matching, types, ranges, clear errors."""

from pathlib import Path
import re
import textwrap

import pytest

from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.errors import ParamsFileError
from azimut_force_guide.parameters import PIPELINE_PARAMETERS
from azimut_force_guide.params_file import node_matches, read_node_parameters
from azimut_force_guide.replay import load_pipeline_params

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'azimut3.yaml'


def params_file(tmp_path, text):
    path = tmp_path / 'params.yaml'
    path.write_text(textwrap.dedent(text))
    return path


def read(path):
    return read_node_parameters(path, 'force_guide', PIPELINE_PARAMETERS)


def test_shipped_config_is_exactly_the_defaults():
    assert load_pipeline_params(CONFIG) == PipelineParams()


@pytest.mark.parametrize(
    ('pattern', 'matches'),
    [
        ('force_guide', True),
        ('/force_guide', True),
        ('/**', True),
        ('**', True),
        ('/robot/force_guide', True),
        ('/*/force_guide', True),
        ('/*', True),
        ('can_bridge', False),
        ('/force_guide_2', False),
        ('/force*', True),
    ],
)
def test_node_patterns(pattern, matches):
    assert node_matches(pattern, 'force_guide') is matches


def test_sections_apply_in_file_order_and_ints_widen_to_doubles(tmp_path):
    path = params_file(
        tmp_path,
        """\
        /**:
          ros__parameters:
            rate_hz: 200
            use_sim_time: false
        can_bridge:
          ros__parameters:
            anything: 1
        /force_guide:
          ros__parameters:
            rate_hz: 250.0
            filter_order: 3
            wheel_x_m: [1, -1, -1, 1]
    """,
    )
    values = read(path)
    assert values == {'rate_hz': 250.0, 'filter_order': 3, 'wheel_x_m': [1.0, -1.0, -1.0, 1.0]}
    assert isinstance(values['wheel_x_m'][0], float)


def test_nested_names_are_dotted(tmp_path):
    path = params_file(
        tmp_path,
        """\
        force_guide:
          ros__parameters:
            filter:
              bogus: 1.0
    """,
    )
    with pytest.raises(ParamsFileError) as error:
        read(path)
    assert error.value.parameter == 'filter.bogus'


@pytest.mark.parametrize(
    ('body', 'parameter', 'line', 'message'),
    [
        ('    filter_order: 4.5\n', 'filter_order', 3, 'expected integer'),
        ('    filter_order: true\n', 'filter_order', 3, 'expected integer'),
        ('    rate_hz: "fast"\n', 'rate_hz', 3, 'expected double'),
        ('    rate_hz: 100.0\n    torque_deadband_nm: -1.0\n', 'torque_deadband_nm', 4, 'range'),
        ('    wheel_x_m: [0.1, 0.2]\n', 'wheel_x_m', 3, 'expected 4 values'),
        ('    wheel_y_m: [0.1, "a", 0.1, 0.1]\n', 'wheel_y_m', 3, 'list of doubles'),
        ('    max_wheel_speed_m_s: .nan\n', 'max_wheel_speed_m_s', 3, 'finite'),
        ('    rate_hz: 100.0\n    no_such_thing: 1\n', 'no_such_thing', 4, 'unknown parameter'),
    ],
)
def test_bad_parameter_names_file_line_and_parameter(tmp_path, body, parameter, line, message):
    path = params_file(tmp_path, 'force_guide:\n  ros__parameters:\n' + body)
    with pytest.raises(ParamsFileError) as error:
        read(path)
    assert error.value.parameter == parameter
    assert error.value.line == line
    text = str(error.value)
    assert text.startswith(f'{path}:{line}: parameter {parameter!r}: ') and message in text


def test_cross_check_failure_names_the_parameter(tmp_path):
    path = params_file(
        tmp_path,
        """\
        force_guide:
          ros__parameters:
            rate_hz: 8.0
    """,
    )
    with pytest.raises(ParamsFileError) as error:
        load_pipeline_params(path)
    assert error.value.parameter == 'filter_cutoff_hz' and 'Nyquist' in str(error.value)


@pytest.mark.parametrize(
    ('text', 'message'),
    [
        ('force_guide: [1, 2\n', 'not valid YAML'),
        ('- 1\n- 2\n', 'expected a mapping'),
        ('force_guide:\n  rate_hz: 1.0\n', 'no ros__parameters'),
    ],
)
def test_not_a_parameters_file(tmp_path, text, message):
    with pytest.raises(ParamsFileError, match=message):
        read(params_file(tmp_path, text))


def test_missing_file(tmp_path):
    with pytest.raises(ParamsFileError, match='cannot open'):
        read(tmp_path / 'nope.yaml')


def test_empty_file_means_defaults(tmp_path):
    assert read(params_file(tmp_path, '')) == {}


def test_shipped_config_bridge_section_is_the_defaults():
    from azimut_force_guide.parameters import BRIDGE_PARAMETERS

    values = read_node_parameters(CONFIG, 'can_bridge', BRIDGE_PARAMETERS)
    defaults = {spec.name: spec.default for spec in BRIDGE_PARAMETERS}
    assert values and all(defaults[name] == value for name, value in values.items())


@pytest.mark.parametrize(
    ('text', 'message'),
    [
        ('true:\n  ros__parameters:\n    rate_hz: 1.0\n', None),  # a node called 'true'
        ('force_guide:\n  ros__parameters:\n    rate_hz: 1' + '0' * 400 + '\n', 'range'),
        (
            'force_guide:\n  ros__parameters:\n    wheel_x_m: [1' + '0' * 400 + ', 0, 0, 0]\n',
            'range',
        ),
    ],
)
def test_odd_yaml_is_handled_without_a_traceback(tmp_path, text, message):
    path = params_file(tmp_path, text)
    if message is None:
        assert read(path) == {}
    else:
        with pytest.raises(ParamsFileError, match=message):
            read(path)


def test_merge_keys_are_read(tmp_path):
    path = params_file(
        tmp_path,
        """\
        force_guide:
          <<: {ros__parameters: {rate_hz: 250.0}}
    """,
    )
    assert read(path) == {'rate_hz': 250.0}


def test_non_utf8_file(tmp_path):
    path = tmp_path / 'latin1.yaml'
    path.write_bytes('# d\xe9faut\nforce_guide:\n  ros__parameters: {}\n'.encode('latin-1'))
    with pytest.raises(ParamsFileError, match='not UTF-8'):
        read(path)


def test_the_commented_robot_configuration_is_the_demos(tmp_path):
    # config/azimut3.yaml carries the recommended robot configuration commented out; the
    # demo runs it on the simulated robot: the two must not drift apart.
    lines = CONFIG.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if 'Issue 12' in line)
    setting = re.compile(r'^    # ([a-z][a-z0-9_]*: .*)$')
    settings = ['    ' + m.group(1) for m in map(setting.match, lines[start:]) if m]
    uncommented = params_file(tmp_path, 'force_guide:\n  ros__parameters:\n')
    uncommented.write_text(uncommented.read_text() + '\n'.join(settings) + '\n')
    recommended = load_pipeline_params(uncommented)
    assert recommended == load_pipeline_params(CONFIG.parent / 'demo.yaml')
    assert recommended != PipelineParams()
    assert recommended.filter_type == 'butterworth' and recommended.compensates_inertia
