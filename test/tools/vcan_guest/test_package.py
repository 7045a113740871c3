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

"""The harness package itself: stdlib only, and every module says what it is for."""

import ast
import sys

import pytest

from .loader import TOOL_DIR

SOURCES = sorted((TOOL_DIR / 'harness').glob('*.py')) + [TOOL_DIR / 'vcan_guest.py']


@pytest.mark.parametrize('path', SOURCES, ids=lambda p: p.name)
def test_stdlib_only_and_documented(path):
    tree = ast.parse(path.read_text(), str(path))
    assert ast.get_docstring(tree), f'{path.name} has no module docstring'
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names = [node.module]
        else:
            continue
        for name in names:
            top = name.split('.')[0]
            assert top in sys.stdlib_module_names or (
                path.name == 'vcan_guest.py' and top == 'harness'
            ), f'{path.name} imports {name}'
