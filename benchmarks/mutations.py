"""Proof that the test suite can fail: deliberate faults, each in a temporary copy of the repo.

Each mutation replaces one exact piece of source text by a faulty one (a timing method made
uniformly slower, the validator blind to one rule, the sort returning the report's order, IK
off by 1 mm, ...), in a fresh copy of the repository's tracked files; then the quick suite
(``pytest -m "not slow"``, as ``make test-fast`` runs it, stopping at the first failure) runs
in that copy with this interpreter. A mutation is *caught* when the suite fails, *missed* when
it passes. A mutation whose source text is no longer in the code is reported ``STALE`` (the
code moved: update the mutation), so the report never claims a fault it did not inject.

    python benchmarks/mutations.py [--only NAME ...] [--full] [--json FILE]

``--full`` runs the whole suite (slow tests too) for a mutation the quick suite misses. The exit
code is 1 when any mutation is missed or stale. A control run of the unmutated copy comes
first: if the suite fails there, the script stops (exit 2), since a failure would prove
nothing. The output table goes into docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Mutation:
    """One deliberate fault.

    Attributes:
        name: Short name used in the report and by ``--only``.
        what: What the fault does, in words.
        path: File it changes, relative to the repository root.
        old: Exact source text replaced (must occur exactly once).
        new: The faulty text.
    """

    name: str
    what: str
    path: str
    old: str
    new: str


MUTATIONS: tuple[Mutation, ...] = (
    Mutation(
        "toppra-slower",
        "toppra's legs uniformly 4 % slower (still valid)",
        "scara_traj/timing/toppra_.py",
        "def time_leg_toppra(",
        "def time_leg_toppra(*args, **kwargs):\n"
        "    traj = _time_leg_toppra(*args, **kwargs)\n"
        "    from scara_traj.trajectory import Trajectory\n"
        "    return Trajectory(\n"
        "        tuple(s.time_scaled(1 / 1.04) for s in traj.segments), traj.info,\n"
        "        tuple(e.shifted(e.time_s * 0.04) for e in traj.events), traj.method,\n"
        "        traj.jerk_limited, traj.places)\n\n\n"
        "def _time_leg_toppra(",
    ),
    Mutation(
        "ruckig-slower",
        "ruckig's legs uniformly 4 % slower (still valid)",
        "scara_traj/timing/ruckig_.py",
        "def time_leg_ruckig(",
        "def time_leg_ruckig(*args, **kwargs):\n"
        "    traj = _time_leg_ruckig(*args, **kwargs)\n"
        "    from scara_traj.trajectory import Trajectory\n"
        "    return Trajectory(\n"
        "        tuple(s.time_scaled(1 / 1.04) for s in traj.segments), traj.info,\n"
        "        tuple(e.shifted(e.time_s * 0.04) for e in traj.events), traj.method,\n"
        "        traj.jerk_limited, traj.places)\n\n\n"
        "def _time_leg_ruckig(",
    ),
    Mutation(
        "validator-no-velocity",
        "the validator never checks joint velocities",
        "scara_traj/validation/quantities.py",
        '    checks = [("velocity", samples.qd, limits.joints.velocity)]\n',
        "    checks = []\n",
    ),
    Mutation(
        "validator-no-continuity",
        "the validator never checks continuity at segment junctions",
        "scara_traj/validation/rules.py",
        '        out += _worst("continuity", order, err, tol, tj)\n',
        "        pass\n",
    ),
    Mutation(
        "sort-is-seed",
        "the sort optimiser returns the report's order",
        "scara_traj/sequencing/milp.py",
        "def optimise_sort(",
        "def optimise_sort(work, board, cache, start=None, empty_slots=None, solver='highs',\n"
        "                  times=None, formulation='flow'):\n"
        "    from scara_traj.sequencing.problem import seed_sort, sort_times\n\n"
        "    _optimise_sort(work, board, cache, start, empty_slots, solver, times, formulation)\n"
        "    times = times or sort_times(work, board, cache, start, empty_slots)\n"
        "    return seed_sort(work, board, times, empty_slots)\n\n\n"
        "def _optimise_sort(",
    ),
    Mutation(
        "ik-1mm",
        "inverse kinematics off by 1 mm along x",
        "scara_traj/kinematics.py",
        "    x, y, z, theta = np.moveaxis(pose, -1, 0)\n",
        "    x, y, z, theta = np.moveaxis(pose, -1, 0)\n    x = x + 0.001\n",
    ),
)


CONTROL = Mutation(
    "control", "no fault: the copy must pass", "pyproject.toml", "[build-system]", "[build-system]"
)
"""The control run: the copy unchanged, which the suite must pass (else nothing is proven)."""


def _copy_repo(dest: Path) -> None:
    """The tracked files of the working tree (as they are now) into ``dest``."""
    files = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    ).stdout.split(b"\0")
    for raw in files:
        if not raw:
            continue
        rel = Path(raw.decode())
        src = ROOT / rel
        if not src.is_file():
            continue
        (dest / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dest / rel)


def _apply(copy: Path, m: Mutation) -> bool:
    path = copy / m.path
    if not path.is_file():
        return False
    text = path.read_text(encoding="utf-8")
    if text.count(m.old) != 1:
        return False
    path.write_text(text.replace(m.old, m.new, 1), encoding="utf-8")
    return True


def _pytest(copy: Path, full: bool) -> tuple[int, str]:
    """Run the suite in ``copy`` (its own sources first on sys.path); (exit code, culprit)."""
    args = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider"]
    if not full:
        args += ["-m", "not slow"]
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(copy), PYTHONDONTWRITEBYTECODE="1")
    proc = subprocess.run(args, cwd=copy, env=env, capture_output=True, text=True)
    culprit = ""
    for line in proc.stdout.splitlines():
        if line.startswith(("FAILED ", "ERROR ")):
            culprit = line.split(" ", 1)[1].split(" - ")[0]
            break
    return proc.returncode, culprit


def _check_copy_is_used(copy: Path) -> None:
    """The copy's package, not the installed (editable) one, must be what the suite imports."""
    env = dict(os.environ, PYTHONPATH=str(copy))
    out = subprocess.run(
        [sys.executable, "-c", "import scara_traj; print(scara_traj.__file__)"],
        cwd=copy,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    if not Path(out).resolve().is_relative_to(copy.resolve()):
        raise SystemExit(f"mutations: the suite would import {out}, not the mutated copy")


def run(mutation: Mutation, full: bool) -> dict:
    """Apply one mutation in a fresh copy and run the suite; the outcome as plain data."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="scara-mut-") as tmp:
        copy = Path(tmp)
        _copy_repo(copy)
        if not _apply(copy, mutation):
            return {"name": mutation.name, "what": mutation.what, "outcome": "STALE", "by": ""}
        _check_copy_is_used(copy)
        rc, culprit = _pytest(copy, full=False)
        suite = "test-fast"
        if rc == 0 and full:
            rc, culprit = _pytest(copy, full=True)
            suite = "test"
    outcome = "caught" if rc not in (0, 5) else "MISSED"
    return {
        "name": mutation.name,
        "what": mutation.what,
        "outcome": outcome,
        "suite": suite,
        "by": culprit,
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", nargs="*", default=None, help="names of the mutations to run")
    p.add_argument("--full", action="store_true", help="whole suite when the quick one misses")
    p.add_argument("--json", default=None, help="write the results as JSON")
    p.add_argument("--no-control", action="store_true", help="skip the unmutated control run")
    args = p.parse_args(argv)
    chosen = [m for m in MUTATIONS if args.only is None or m.name in args.only]
    unknown = set(args.only or ()) - {m.name for m in MUTATIONS}
    if unknown:
        print(f"mutations: unknown mutation(s) {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    if not args.no_control:
        control = run(CONTROL, full=False)
        if control["outcome"] != "MISSED":
            print(
                f"mutations: the unmutated copy fails ({control['by']}): fix the suite first",
                file=sys.stderr,
            )
            return 2
        print(f"control: the unmutated copy passes test-fast ({control['wall_s']} s)")
    rows = []
    print(f"{'mutation':26s} {'outcome':8s} {'suite':9s} {'wall [s]':>8s}  caught by")
    for m in chosen:
        row = run(m, args.full)
        rows.append(row)
        print(
            f"{row['name']:26s} {row['outcome']:8s} {row.get('suite', ''):9s} "
            f"{row.get('wall_s', 0):8.1f}  {row['by']}",
            flush=True,
        )
    caught = sum(r["outcome"] == "caught" for r in rows)
    print(f"{caught} of {len(rows)} faults caught")
    if args.json:
        Path(args.json).write_text(json.dumps({"mutations": rows}, indent=2) + "\n")
    return 0 if caught == len(rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
