"""Make the legs shipped with the package: ``scara_traj/data/legs.jsonl.xz``
(:mod:`scara_traj.timing.shipped`).

    python benchmarks/ship_legs.py [--out scara_traj/data/legs.jsonl.xz]

Runs ``scara-traj bench`` (every leg it asks for on the bundled robot and cell, by every
method, the stop-and-go stand-in's planning legs included) into an empty store with the shipped
legs turned off, packs the entries with a manifest (store format, package version, timing-code
fingerprint), then runs ``scara-traj bench`` on another empty store with the new archive and
checks that it times no leg. Run it after any change to the timing code
(``tests/infra/test_shipped_legs.py`` fails until then).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _cli(args: list[str], env: dict[str, str]) -> None:
    """``scara-traj *args`` in a fresh process (its output kept for the error, if any)."""
    subprocess.run(
        [sys.executable, "-m", "scara_traj", *args],
        env=env,
        check=True,
        capture_output=True,
        text=True,
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "scara_traj" / "data" / "legs.jsonl.xz")
    args = parser.parse_args(argv)

    from scara_traj._version import __version__
    from scara_traj.timing import LegStore
    from scara_traj.timing.shipped import ENV_VAR, pack
    from scara_traj.timing.store import FORMAT, source_fingerprint

    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "store"
        env = {**os.environ, ENV_VAR: "0", "SCARA_TRAJ_CACHE": str(store)}
        t0 = time.perf_counter()
        _cli(["bench", "-q", "--json", str(Path(tmp) / "fill.json")], env)
        print(f"bench from nothing: {time.perf_counter() - t0:.1f} s")
        filled = LegStore(store)
        entries = [f.read_bytes() for f in filled.entry_files()]
        manifest = {
            "format": FORMAT,
            "package": __version__,
            "code": source_fingerprint(),
            "entries": len(entries),
            "methods": dict(filled.summary().by_method),  # from the entries' headers
            "made_by": "benchmarks/ship_legs.py",
        }
        size = pack(entries, manifest, args.out)
        print(f"wrote {args.out}: {len(entries)} legs, {size / 1e6:.2f} MB")
        check = Path(tmp) / "check"
        env = {**os.environ, "SCARA_TRAJ_CACHE": str(check)}
        env.pop(ENV_VAR, None)
        t0 = time.perf_counter()
        _cli(["bench", "-q", "--json", str(Path(tmp) / "bench.json")], env)
        wall = time.perf_counter() - t0
        written = LegStore(check).entry_files()
        print(f"bench, empty store, shipped legs: {wall:.1f} s, {len(written)} legs timed")
        if written:
            print("error: bench still timed legs the archive should hold", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
