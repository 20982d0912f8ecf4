"""The public API: every name in ``__all__`` resolves, and the core stays light."""

from __future__ import annotations

import subprocess
import sys

import scara_traj


def test_the_public_api_is_small_and_holds_the_extension_point():
    """About twenty names: load, build, time, validate, export, and register a method."""
    assert len(scara_traj.__all__) <= 25
    for name in ("load_robot", "Workcell", "time_cycle", "validate", "to_csv", "register"):
        assert name in scara_traj.__all__, name
    assert scara_traj.__version__ != "unknown"  # read from the installed package's metadata


def test_every_name_in_all_resolves():
    for name in scara_traj.__all__:
        assert getattr(scara_traj, name) is not None, name
    assert len(set(scara_traj.__all__)) == len(scara_traj.__all__)


def test_import_does_not_pull_plotting_or_solvers():
    code = (
        "import sys, scara_traj; "
        "print(','.join(m for m in ('matplotlib', 'toppra', 'casadi') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
