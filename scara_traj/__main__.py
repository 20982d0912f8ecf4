"""``python -m scara_traj``: the ``scara-traj`` command (:func:`scara_traj.cli.main`)."""

import sys

from scara_traj.cli import main

sys.exit(main())
