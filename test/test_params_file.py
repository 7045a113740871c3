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

"""Reading ROS 2 parameters files without ROS: matching, types, ranges, clear errors."""

from pathlib import Path
import re
import textwrap

from azimut_force_guide.cli import main, ROBOT_FILE_HEADER
from azimut_force_guide.core.params import PipelineParams
from azimut_force_guide.errors import ParamsFileError
from azimut_force_guide.parameters import (
    PIPELINE_PARAMETERS,
    pipeline_params_from_values,
    robot_file_sections,
    ROBOT_PROFILE,
    robot_profile_notes,
    robot_profile_values,
)
from azimut_force_guide.params_file import (
    node_matches,
    read_node_parameters,
    render_parameters_file,
)
from azimut_force_guide.replay import load_pipeline_params
import pytest
import yaml

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'azimut3.yaml'


def params_file(tmp_path, text):
    path = tmp_path / 'params.yaml'
    path.write_text(textwrap.dedent(text))
    return path


def read(path):
    return read_node_parameters(path, 'force_guide', PIPELINE_PARAMETERS)


def test_the_shipped_file_is_written_from_the_declarations(tmp_path):
    # Regenerate it with: python3 -m azimut_force_guide params-file --out config/azimut3.yaml
    expected = render_parameters_file(
        robot_file_sections(), robot_profile_values(), ROBOT_FILE_HEADER, robot_profile_notes()
    )
    assert main(['params-file', '--out', str(tmp_path / 'written.yaml')]) == 0
    assert (tmp_path / 'written.yaml').read_text() == expected
    assert CONFIG.read_text() == expected


def test_the_shipped_file_gives_the_replay_the_robot_profile_over_the_defaults():
    values = {**{s.name: s.default for s in PIPELINE_PARAMETERS}, **robot_profile_values()}
    assert load_pipeline_params(CONFIG) == pipeline_params_from_values(values)


@pytest.mark.parametrize(
    ('pattern', 'namespace', 'matches'),
    [
        ('force_guide', '/', True),
        ('/force_guide', '/', True),
        ('force_guide', '/robot', False),  # a plain name is the root namespace's node
        ('/**', '/', True),
        ('/**', '/robot/left', True),
        ('/**/force_guide', '/', True),  # ** is any number of levels, none included
        ('/**/force_guide', '/robot/left', True),
        ('/robot/force_guide', '/robot', True),
        ('/*/force_guide', '/robot', True),
        ('/*/force_guide', '/', False),  # * is exactly one level
        ('/*', '/', True),
        ('/force_guide_2', '/', False),
        ('/force*', '/', False),  # no partial matches
    ],
)
def test_node_patterns_as_rcl_matches_them(pattern, namespace, matches):
    assert node_matches(pattern, 'force_guide', namespace) is matches


def test_sections_apply_in_file_order(tmp_path):
    path = params_file(
        tmp_path,
        """\
        /**:
          ros__parameters:
            rate_hz: 200.0
            use_sim_time: false
        can_bridge:
          ros__parameters:
            anything: 1
        /force_guide:
          ros__parameters:
            rate_hz: 250.0
            filter_order: 3
            wheel_x_m: [1.0, -1.0, -1.0, 1.0]
    """,
    )
    values = read(path)
    assert values == {'rate_hz': 250.0, 'filter_order': 3, 'wheel_x_m': [1.0, -1.0, -1.0, 1.0]}


@pytest.mark.parametrize(
    ('line', 'message'),
    [
        ('rate_hz: 100', 'expected double, got integer 100 (write it with a decimal point)'),
        ('wheel_x_m: [1, -1, -1, 1]', 'expected a list of doubles (with decimal points)'),
    ],
)
def test_an_integer_is_not_a_double_as_for_rclpy(tmp_path, line, message):
    path = params_file(tmp_path, f'force_guide:\n  ros__parameters:\n    {line}\n')
    with pytest.raises(ParamsFileError, match=re.escape(message)):
        read(path)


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


@pytest.mark.parametrize(
    ('text', 'message'),
    [
        ('true:\n  ros__parameters:\n    rate_hz: 1.0\n', None),  # a node called 'true'
        ('force_guide:\n  ros__parameters:\n    rate_hz: 1' + '0' * 400 + '.0\n', 'finite'),
        ('force_guide:\n  ros__parameters:\n    rate_hz: 1' + '0' * 400 + '\n', 'double'),
        (
            'force_guide:\n  ros__parameters:\n    wheel_x_m: [1'
            + '0' * 400
            + '.0, 0.0, 0.0, 0.0]\n',
            'finite',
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


def test_the_robot_file_turns_on_the_measured_configuration():
    # The robot's file runs the configuration bench/control_quality.py measured; every value of
    # it says why, and the demo (azimut3.yaml, then demo.yaml) runs the same.
    robot = load_pipeline_params(CONFIG)
    assert robot != PipelineParams()
    assert robot.filter_type == 'butterworth' and robot.compensates_inertia
    assert all(setting.why for setting in ROBOT_PROFILE.values())
    demo = yaml.safe_load((CONFIG.parent / 'demo.yaml').read_text())
    assert set(demo) == {'/**/force_guide', '/**/azimut3_sim'}
    assert not set(demo['/**/force_guide']['ros__parameters']) & set(ROBOT_PROFILE)
