"""Import the vcan guest harness (tools/vcan_guest/harness) by path, under a private name.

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
    """The harness module `module` (e.g. 'initramfs'), imported from TOOL_DIR/harness."""
    if PACKAGE not in sys.modules:
        init = TOOL_DIR / 'harness' / '__init__.py'
        spec = importlib.util.spec_from_file_location(
            PACKAGE, init, submodule_search_locations=[str(init.parent)]
        )
        package = importlib.util.module_from_spec(spec)
        sys.modules[PACKAGE] = package
        spec.loader.exec_module(package)
    return importlib.import_module(f'{PACKAGE}.{module}')
