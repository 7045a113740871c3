"""Linters as tests: ruff everywhere (flake8 + pep257 rules), the ament linters where present.

On the robot `colcon test` runs ament_flake8 and ament_pep257 as ros2/demos does; on a machine
without ROS those are not installable, and their tests say so (skipped, never passed), while
the equivalent ruff rules (pyproject.toml) run here.
"""

from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff():
    done = subprocess.run(
        [sys.executable, '-m', 'ruff', 'check', '--no-cache', '--output-format', 'concise', '.'],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stdout + done.stderr


@pytest.mark.linter
def test_flake8():
    main_with_errors = pytest.importorskip('ament_flake8.main').main_with_errors
    rc, errors = main_with_errors(argv=[str(ROOT)])
    assert rc == 0, f'Found {len(errors)} code style errors / warnings:\n' + '\n'.join(errors)


@pytest.mark.linter
def test_pep257():
    main = pytest.importorskip('ament_pep257.main').main
    assert main(argv=[str(ROOT / 'azimut_force_guide'), str(ROOT / 'test')]) == 0
