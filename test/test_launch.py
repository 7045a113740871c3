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

"""The launch file: checked statically here; built for real where launch_ros is installed."""

import ast
import importlib.util
from pathlib import Path
import re

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'launch' / 'force_guide.launch.py'


def console_scripts():
    text = (ROOT / 'setup.py').read_text()
    return set(re.findall(r"'(\w+) = azimut_force_guide\.nodes\.\w+:main'", text))


def test_launch_file_names_installed_executables_and_is_installed():
    tree = ast.parse(LAUNCH.read_text())
    executables = {
        node.value.value
        for node in ast.walk(tree)
        if isinstance(node, ast.keyword) and node.arg == 'executable'
    }
    assert executables == {'can_bridge', 'force_guide'}
    assert executables <= console_scripts()
    assert "glob('launch/*.launch.py')" in (ROOT / 'setup.py').read_text()


def test_launch_description_builds():
    pytest.importorskip('launch_ros', reason='launch_ros is not installable here (no ROS apt)')
    spec = importlib.util.spec_from_file_location('force_guide_launch', LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    names = [getattr(e, 'name', None) for e in description.entities]
    assert {'params_file', 'can_interface', 'auto_enable'} <= set(names)
