"""``scara-traj cache``: the persistent leg store — where it is, what it holds, empty it, fill it.

``cache info`` prints the store's folder, its entries and their size per timing method, and
the legs shipped with the package (:mod:`scara_traj.timing.shipped`);
``cache clear`` removes every entry (nothing else in the folder); ``cache prefill`` times into it
every leg ``bench`` asks for (the reference game, or ``--moves``) for the methods that persist
(``--methods``), in worker processes, so that the first ``bench`` or ``export`` is quick.
``--cache DIR`` names another store than the default (``$SCARA_TRAJ_CACHE``, else the user's
cache folder).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from scara_traj.cli.common import (
    add_motion_args,
    add_moves_args,
    add_setup_args,
    load_work,
    read_moves,
)
from scara_traj.cli.latency_bench import method_list
from scara_traj.cli.store_fill import StoreFill
from scara_traj.errors import UsageError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("cache", help="show, clear or fill the persistent leg store")
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    for name, text in (
        ("info", "where the store is, its entries and their size per method"),
        ("clear", "remove every entry of the store"),
        ("prefill", "time into the store every leg bench asks for"),
    ):
        a = actions.add_parser(name, help=text)
        if name != "prefill":
            a.add_argument(
                "--cache",
                default=None,
                metavar="DIR",
                help="the store's folder (default: $SCARA_TRAJ_CACHE, else the user's cache "
                "folder, ~/.cache/scara-traj)",
            )
        else:  # --cache comes with the motion arguments
            add_moves_args(a, help="transcript (default: bench's reference game)")
            a.add_argument(
                "--methods",
                default=None,
                metavar="METHOD,METHOD,...",
                help="timing methods to fill (default: every method that persists)",
            )
            add_setup_args(a)
            add_motion_args(a)
    p.set_defaults(run=run)


def _store(args: argparse.Namespace):  # noqa: ANN202 - a LegStore
    from scara_traj.timing import LegStore

    return LegStore(Path(args.cache)) if args.cache is not None else LegStore.default()


def _megabytes(size_bytes: int) -> str:
    return f"{size_bytes / 1e6:.1f} MB"


def _prefill(args: argparse.Namespace, store) -> int:  # noqa: ANN001 - a LegStore
    from scara_traj.cli.bench import REFERENCE_GAME
    from scara_traj.cycle import own_plan
    from scara_traj.cycle_legs import cycle_legs
    from scara_traj.game import parse_transcript
    from scara_traj.timing import LegCache, fill_caches, get_method
    from scara_traj.validation import limit_set

    if args.no_cache:
        raise UsageError("cache prefill: --no-cache leaves nothing to fill")
    names = method_list(args.methods)
    chosen = [get_method(n) for n in names if get_method(n).persist]
    if not chosen:
        raise UsageError(f"cache prefill: none of {', '.join(names)} persists its legs")
    work = load_work(args)
    limits = limit_set(work, args.speed, args.payload)
    text = read_moves(args)
    moves = parse_transcript(text if text is not None else REFERENCE_GAME.read_text(), 3)
    jobs = []
    for m in chosen:
        policy, order = own_plan(m.name)
        legs = cycle_legs(work, moves, limits, policy, order)
        jobs.append((LegCache(work, m.name, limits, store=store), legs))
    with StoreFill(args, store, "leg store") as bar:
        timed = fill_caches(jobs, progress=bar)
    total = sum(len(legs) for _, legs in jobs)
    stores = {id(c.leg_store): c.leg_store for c, _ in jobs if c.leg_store is not None}
    shipped = sum(s.stats.shipped for s in stores.values())  # one store, several caches
    also = f" ({shipped} of them shipped with the package)" if shipped else ""
    print(
        f"leg store {store.root}: {total} legs of {', '.join(m.name for m in chosen)}, "
        f"{timed} timed now, {total - timed} there already{also}"
    )
    return 0


def run(args: argparse.Namespace) -> int:
    store = _store(args)
    if args.action == "prefill":
        return _prefill(args, store)
    if args.action == "clear":
        gone = store.clear()
        size = _megabytes(gone.size_bytes)
        print(f"leg store {store.root}: removed {gone.entries} entries ({size})")
        return 0
    info = store.summary()
    if not store.root.exists():
        print(f"leg store {store.root}: empty (not created yet)")
    else:
        methods = ", ".join(f"{m} {n}" for m, n in info.by_method.items()) or "none"
        print(f"leg store {store.root}: {info.entries} entries, {_megabytes(info.size_bytes)}")
        print(f"entries per method: {methods}")
    print(_shipped_line())
    return 0


def _shipped_line() -> str:
    """What the legs shipped with the package hold, and whether they are used."""
    from scara_traj._version import __version__
    from scara_traj.timing.shipped import ENV_VAR, archive_path, enabled, read_archive
    from scara_traj.timing.store import FORMAT, source_fingerprint

    try:
        shipped = read_archive(archive_path())
    except (OSError, ValueError) as err:
        return f"shipped legs: none ({type(err).__name__})"
    methods = ", ".join(f"{m} {n}" for m, n in shipped.manifest.get("methods", {}).items())
    what = f"shipped legs: {len(shipped.entries)} ({methods}), read-only"
    if not enabled():
        return f"{what}, turned off by ${ENV_VAR}"
    if not shipped.current(__version__, source_fingerprint(), FORMAT):
        return f"{what}, made for another version or timing code: unused"
    return f"{what}, used for a leg the store does not hold"


__all__ = ["add_parser", "run"]
