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

"""The executables: each runs its node's main; a Ctrl-C before the node runs ends quietly."""

import re
import sys
import types

from azimut_force_guide import entry_points
import pytest

from .support import ROOT


def fake_node_module(monkeypatch, name, main):
    module = types.ModuleType(f'azimut_force_guide.nodes.{name}')
    module.main = main
    monkeypatch.setitem(sys.modules, module.__name__, module)


@pytest.mark.parametrize('name', ['can_bridge', 'force_guide', 'bringup', 'simulator'])
def test_each_executable_runs_its_nodes_main(monkeypatch, name):
    calls = []
    fake_node_module(monkeypatch, name, lambda args: calls.append(args) or 7)
    assert getattr(entry_points, name)() == 7 and calls == [None]


def test_a_ctrl_c_before_the_node_runs_ends_with_130_and_no_traceback(monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt

    fake_node_module(monkeypatch, 'can_bridge', interrupted)
    assert entry_points.can_bridge() == 130
    assert capsys.readouterr().err == ''


def test_setup_py_installs_exactly_these_executables():
    text = (ROOT / 'setup.py').read_text()
    scripts = dict(re.findall(r"'(\w+) = azimut_force_guide\.entry_points:(\w+)'", text))
    names = ['can_bridge', 'force_guide', 'bringup', 'simulator']
    assert scripts == {name: name for name in names}
