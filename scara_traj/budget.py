"""The sample budget: how many samples any one sampling may create.

Every sampling of a trajectory (dense validation, slow-down fits, exports, plots) asks
:func:`sample_count` first, which refuses, before anything is allocated, a count above
:data:`MAX_SAMPLES` with a :class:`~scara_traj.errors.BudgetError`. Limits and speed factors
have floors (``config.MIN_SPEED``, ``config.MIN_RATE_LIMIT``); the budget catches what their
combinations still make too long (docs/errors.md, timing). A trajectory file read back
(``scara-traj check``) is bounded by the same budget: at most :data:`MAX_FILE_BYTES` bytes and
:data:`MAX_SAMPLES` rows.
"""

from __future__ import annotations

import math

from scara_traj.errors import BudgetError

MAX_SAMPLES = 2_000_000
"""Most samples one sampling may create: 2000 s (33 min) of trajectory at 1 kHz. A sample of
every joint's position, velocity, acceleration and jerk is 17 floats, about 140 bytes, and a
few times that while computing torques: about 1 GB at the budget."""

MAX_FILE_BYTES_PER_SAMPLE = 512
"""Bytes one sample may take in a trajectory file (``scara-traj check``), generously: a CSV row
of 13 ``repr`` floats and the magnet is at most about 330 bytes (typically 250), a sample of
the JSON export (``indent=1``, a number a line) about 430."""

MAX_FILE_BYTES = MAX_SAMPLES * MAX_FILE_BYTES_PER_SAMPLE
"""Most bytes a trajectory file may have (1,024 MB): the sample budget's samples at
:data:`MAX_FILE_BYTES_PER_SAMPLE` each. A larger file, or a device that never ends
(``/dev/zero``), is refused before it is read (:func:`scara_traj.reading.open_bounded`)."""


def sample_count(duration_s: float, rate_hz: float, extra: int = 0) -> int:
    """Samples of a uniform grid over ``duration_s`` at ``rate_hz``, both ends included
    (at least 2), plus ``extra`` (knots ...), checked against the budget.

    Args:
        duration_s: Duration in [s] (may be huge or infinite: then refused).
        rate_hz: Sampling rate in [Hz].
        extra: Further samples the caller adds to the grid.

    Returns:
        The number of uniform samples (without ``extra``).

    Raises:
        BudgetError: when the samples, ``extra`` included, would exceed :data:`MAX_SAMPLES`.
    """
    n = duration_s * rate_hz  # a float: 1e300 s or inf s does not overflow an int here
    if not n + extra <= MAX_SAMPLES - 1:  # also refuses nan
        what = f"a {duration_s:.6g} s trajectory at {rate_hz:g} Hz"
        total = n + 1 + extra if math.isfinite(n) else math.inf
        raise BudgetError(total, MAX_SAMPLES, what)
    return max(2, math.ceil(n) + 1)
