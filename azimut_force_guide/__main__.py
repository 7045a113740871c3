"""``python3 -m azimut_force_guide``: see :mod:`azimut_force_guide.cli`."""

import sys

from azimut_force_guide.cli import main

if __name__ == '__main__':
    sys.exit(main())
