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
Import the vcan guest harness (tools/vcan_guest/harness) by path, under a private name.

The harness is no installed package: tools/vcan_guest/vcan_guest.py puts its directory on
sys.path when it runs. The tests load the same package from its file instead, registered as
`_vcan_guest_harness` (its modules import each other relatively), so nothing on sys.path
changes and no other `harness` module can be picked up.
"""

import importlib
import importlib.util
from pathlib import Path
import sys

TOOL_DIR = Path(__file__).resolve().parents[3] / 'tools' / 'vcan_guest'
PACKAGE = '_vcan_guest_harness'


def load(module):
    """Import the harness module `module` (e.g. 'initramfs') from TOOL_DIR/harness."""
    if PACKAGE not in sys.modules:
        init = TOOL_DIR / 'harness' / '__init__.py'
        spec = importlib.util.spec_from_file_location(
            PACKAGE, init, submodule_search_locations=[str(init.parent)]
        )
        package = importlib.util.module_from_spec(spec)
        sys.modules[PACKAGE] = package
        spec.loader.exec_module(package)
    return importlib.import_module(f'{PACKAGE}.{module}')
