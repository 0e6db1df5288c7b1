"""``python -m uav_coop.cli``: the ``uavcoop`` command."""

import sys

from uav_coop.cli import main

sys.exit(main())
