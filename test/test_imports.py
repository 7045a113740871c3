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

"""The algorithm core runs without ROS: it imports only the standard library, numpy and scipy."""

import json
import subprocess
import sys

import pytest

PROBE = """
import json, sys
before = set(sys.modules)
import {module}
loaded = sorted({{name.split('.')[0] for name in set(sys.modules) - before}})
print(json.dumps(loaded))
"""


def loaded_by(module):
    done = subprocess.run(
        [sys.executable, '-c', PROBE.format(module=module)],
        capture_output=True,
        text=True,
        check=True,
    )
    return set(json.loads(done.stdout))


@pytest.mark.parametrize(
    'module',
    [
        'azimut_force_guide.core',
        'azimut_force_guide.sim.physics',
        'azimut_force_guide.sim.firmware',
        'azimut_force_guide.sim.user',
        'azimut_force_guide.sim.trial',
        'azimut_force_guide.closed_loop',
        'azimut_force_guide.analysis.summary',
        'azimut_force_guide.analysis.trial_data',
        'azimut_force_guide.analysis.metrics',
    ],
)
def test_core_and_simulator_import_only_stdlib_numpy_scipy(module):
    # cython_runtime is the module Cython-compiled parts of scipy register themselves in.
    allowed = set(sys.stdlib_module_names) | {
        'numpy',
        'scipy',
        'azimut_force_guide',
        'cython_runtime',
    }
    # Private helpers of the standard library and of numpy/scipy's own runtime.
    foreign = {name for name in loaded_by(module) - allowed if not name.startswith('_')}
    assert not foreign, f'{module} pulls in {sorted(foreign)}'


@pytest.mark.parametrize(
    'module',
    [
        'azimut_force_guide.core',
        'azimut_force_guide.protocol',
        'azimut_force_guide.replay',
        'azimut_force_guide.cli',
        'azimut_force_guide.sim.bus_runner',
        'azimut_force_guide.analysis.bag_reader',
        'azimut_force_guide.analysis.plots',
        'azimut_force_guide.analysis.report',
        'azimut_force_guide.analysis.can_log',
    ],
)
def test_offline_modules_do_not_import_rclpy(module):
    assert 'rclpy' not in loaded_by(module)
