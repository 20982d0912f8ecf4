"""The bundled configs, shipped inside the package (package data).

The default robot (``cobra_s350.yaml``), a second robot (``cobra_s600.yaml``), the cells
(``tictactoe.yaml``, ``grid4x4.yaml``, ``grid5x5.yaml``) and the reference game of
``scara-traj bench`` (``reference_game.txt``). They are read through :mod:`importlib.resources`,
so an installed wheel finds them from any working directory; a checkout (or an editable install)
reads them where they are, in ``scara_traj/data/``.
"""

from scara_traj.data.bundled import BUNDLED, bundled_dir, bundled_path

__all__ = ["BUNDLED", "bundled_dir", "bundled_path"]
