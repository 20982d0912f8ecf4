"""``python -m scara_traj``: the ``scara-traj`` command (:func:`scara_traj.cli.main`).

Python imports the package before this module runs, so a Ctrl-C during that import (about
half a second) is not the CLI's to handle; the ``scara-traj`` console script enters through
:mod:`scara_traj_entry`, which handles it (docs/user-guide.md, conventions)."""

import sys

from scara_traj.cli import main

sys.exit(main())
