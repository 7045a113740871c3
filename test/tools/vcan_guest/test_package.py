"""The harness package itself: stdlib only, and every module says what it is for."""

import ast
import sys

import pytest

from test.tools.vcan_guest.loader import TOOL_DIR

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
