"""Jobs for the robot: the placements of a game and the clearing of the board (sort).

A :class:`Job` moves one pawn from ``pick`` to ``place`` (location names such as ``s1,3`` or
``c5``); the planner turns a list of jobs into a cycle.

Where every pawn stands is a :class:`CellState`. Each player owns as many pawns as storage
slots, and a pawn only ever stands on a circle or on a slot of its owner, so a state keeps one
invariant: a player's pawns on the grid are exactly as many as that player's empty slots.

During a game a *slot policy* (:class:`SlotPolicy`) chooses which of the player's full slots the
placed pawn is taken from; :data:`SLOT_POLICIES` names the built-in ones (``seed``: slots in
order s·,1 … s·,n, as the report's V+ program). Any object with a ``name`` and a ``choose``
method can be passed instead of a name, so optimised policies plug in from other modules.
The sort of the report (:func:`sort_jobs_seed`) visits the circles in number order and puts each
pawn back on its owner's lowest-numbered empty slot; :func:`require_sort` proves any other sort
feasible.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from math import isqrt
from types import MappingProxyType
from typing import Protocol, runtime_checkable

from scara_traj.cell import Workcell
from scara_traj.config import Cell
from scara_traj.config.cell import circle_name, parse_circle_name, parse_slot_name, slot_name
from scara_traj.errors import InvalidMoveError, ParameterError, ScaraTrajError
from scara_traj.game import Board, Game, replay

PLAYERS = (1, 2)
"""The two players; player 1 moves first."""


@dataclass(frozen=True)
class Job:
    """One pawn moved by the robot.

    Attributes:
        pick: Location the pawn is picked from (``s1,3``, ``c5``).
        place: Location it is placed on.
        player: Owner of the pawn (1 or 2).
    """

    pick: str
    place: str
    player: int


def _cell_of(work: Workcell | Cell) -> Cell:
    """The cell config of a workcell (or the cell itself)."""
    return work.cell if isinstance(work, Workcell) else work


@dataclass(frozen=True)
class CellState:
    """Where every pawn stands: on which circles, and which storage slots are still full.

    Attributes:
        grid: Owner of the pawn on each circle in circle order (index 0 is ``c1``):
            0 empty, 1 or 2 a pawn of that player. Its length is the grid size squared.
        slots: For player 1 then player 2, whether each slot (index 0 is ``s·,1``) holds a
            pawn. A full slot always holds a pawn of its owner.
    """

    grid: tuple[int, ...]
    slots: tuple[tuple[bool, ...], tuple[bool, ...]]

    def __post_init__(self) -> None:
        """Validates the shapes and the pawn count of each player.

        Raises:
            InvalidMoveError: If the grid is not square, holds a value other than 0, 1, 2,
                the two storage rows differ in length, or a player's pawns on the grid are
                not as many as that player's empty slots.
        """
        if not isinstance(self.grid, tuple) or not self.grid:
            raise InvalidMoveError("grid must be a non-empty tuple of circle owners")
        if isqrt(len(self.grid)) ** 2 != len(self.grid):
            raise InvalidMoveError(f"grid of {len(self.grid)} circles is not square")
        for index, value in enumerate(self.grid, 1):
            if type(value) is not int or value not in (0, *PLAYERS):
                raise InvalidMoveError(f"owner of circle c{index} must be 0, 1 or 2: {value!r}")
        if (
            not isinstance(self.slots, tuple)
            or len(self.slots) != 2
            or not all(isinstance(row, tuple) for row in self.slots)
        ):
            raise InvalidMoveError("slots must be a pair of tuples, player 1's then player 2's")
        if len(self.slots[0]) != len(self.slots[1]):
            raise InvalidMoveError(
                f"both players need as many slots: {len(self.slots[0])} and {len(self.slots[1])}"
            )
        for player in PLAYERS:
            on_grid = self.grid.count(player)
            empty = self.empty_slots(player)
            if on_grid != len(empty):
                raise InvalidMoveError(
                    f"player {player} has {on_grid} pawn(s) on the grid but {len(empty)} empty "
                    f"slot(s) ({', '.join(empty) or 'none'}) with {len(self.slots[0])} slots "
                    "per player: each pawn needs a slot of its owner"
                )

    @classmethod
    def start(cls, work: Workcell | Cell) -> CellState:
        """Every pawn in storage, the grid empty (the start of a game).

        Args:
            work: The workcell (or just its cell config): grid size and slots per player.
        """
        cell = _cell_of(work)
        row = (True,) * cell.slots_per_player
        return cls((0,) * cell.grid_size**2, (row, row))

    @classmethod
    def after_game(
        cls, work: Workcell | Cell, board: Board, empty_slots: Iterable[str] | None = None
    ) -> CellState:
        """The state at the end of a game: ``board`` on the grid, some slots empty.

        Args:
            work: The workcell (or just its cell config).
            board: The pawns on the grid.
            empty_slots: Names of the empty slots (``s1,1`` …). By default, what a game from
                full storage with the ``seed`` policy leaves: the first k slots of each player
                empty, k being that player's pawns on the board.

        Returns:
            The state.

        Raises:
            InvalidMoveError: If the board's size is not the cell's, a name is not a slot of
                the cell, or the counts of pawns and empty slots do not fit the storage.
        """
        cell = _cell_of(work)
        n, slots = cell.grid_size, cell.slots_per_player
        if board.size != n:
            raise InvalidMoveError(
                f"a {board.size}x{board.size} board does not fit the {n}x{n} grid of cell "
                f"{cell.name}"
            )
        if empty_slots is None:
            for player in PLAYERS:
                k = board.count(player)
                if k > slots:
                    raise InvalidMoveError(
                        f"player {player} has {k} pawns on the board but only {slots} storage "
                        f"slots in cell {cell.name}"
                    )
            empty_slots = default_empty_slots(board)
        elif isinstance(empty_slots, str):
            raise InvalidMoveError(
                f"empty_slots must be a collection of slot names, not the string {empty_slots!r}"
            )
        full = [[True] * slots, [True] * slots]
        for name in empty_slots:
            player, k = parse_slot_name(name, slots)
            if player == 0:
                raise InvalidMoveError(
                    f"{name!r} is not a storage slot of cell {cell.name} (s1,1 … s2,{slots})"
                )
            full[player - 1][k - 1] = False
        return cls(board.cells, (tuple(full[0]), tuple(full[1])))

    @property
    def size(self) -> int:
        """Grid size n (the grid has n x n circles)."""
        return isqrt(len(self.grid))

    @property
    def slots_per_player(self) -> int:
        """Storage slots of each player."""
        return len(self.slots[0])

    @property
    def to_play(self) -> int:
        """The player placing the next pawn during a game (from the counts on the grid)."""
        return 1 if self.grid.count(1) == self.grid.count(2) else 2

    @property
    def is_sorted(self) -> bool:
        """Whether the grid is empty (and so, every slot full): ready for a new game."""
        return not any(self.grid)

    def full_slots(self, player: int) -> tuple[str, ...]:
        """Names of ``player``'s slots holding a pawn, in slot order."""
        row = self.slots[player - 1]
        return tuple(slot_name(player, k) for k, full in enumerate(row, 1) if full)

    def empty_slots(self, player: int | None = None) -> tuple[str, ...]:
        """Names of the empty slots of ``player`` (both players when None), in slot order."""
        players = PLAYERS if player is None else (player,)
        return tuple(
            slot_name(p, k)
            for p in players
            for k, full in enumerate(self.slots[p - 1], 1)
            if not full
        )

    def owner(self, name: str) -> int:
        """Owner of the pawn at a location (0 when it holds none).

        Raises:
            InvalidMoveError: If ``name`` is neither a circle nor a slot of this state.
        """
        circle = parse_circle_name(name, len(self.grid))
        if circle:
            return self.grid[circle - 1]
        player, k = parse_slot_name(name, self.slots_per_player)
        if player:
            return player if self.slots[player - 1][k - 1] else 0
        raise InvalidMoveError(f"unknown location {name!r}: {self._names()}")

    def pawns(self) -> dict[str, int]:
        """Location name → owner of every pawn, circles first, then each player's full slots
        (what :func:`scara_traj.pawns.pawn_tracks` follows through a trajectory)."""
        out = {circle_name(i): owner for i, owner in enumerate(self.grid, 1) if owner}
        out.update((name, p) for p in PLAYERS for name in self.full_slots(p))
        return out

    def _names(self) -> str:
        return f"circles c1 … c{len(self.grid)}, slots s1,1 … s2,{self.slots_per_player}"

    def problem(self, job: Job) -> str | None:
        """Why ``job`` cannot be done in this state, or None if it can.

        A job takes a pawn of ``job.player`` from ``job.pick`` and puts it on an empty
        ``job.place``: a circle, or a slot of the same player.
        """
        owner = self.owner(job.pick)
        if owner == 0:
            return f"{job.pick} holds no pawn"
        if owner != job.player:
            return f"{job.pick} holds a pawn of player {owner}, not of player {job.player}"
        if self.owner(job.place) != 0:
            return f"{job.place} is already full"
        player, _ = parse_slot_name(job.place, self.slots_per_player)
        if player and player != job.player:
            return (
                f"{job.place} is a slot of player {player}, the pawn belongs to player {job.player}"
            )
        return None

    def apply(self, job: Job) -> CellState:
        """The state after ``job``.

        Raises:
            InvalidMoveError: Naming the job and the reason when it cannot be done
                (see :meth:`problem`), or for an unknown location.
        """
        why = self.problem(job)
        if why is not None:
            raise InvalidMoveError(f"job {_job_text(job)}: {why}")
        grid = list(self.grid)
        rows = [list(self.slots[0]), list(self.slots[1])]
        for name, value in ((job.pick, 0), (job.place, job.player)):
            circle = parse_circle_name(name, len(grid))
            if circle:
                grid[circle - 1] = value
            else:
                player, k = parse_slot_name(name, self.slots_per_player)
                rows[player - 1][k - 1] = value != 0
        return CellState(tuple(grid), (tuple(rows[0]), tuple(rows[1])))


def default_empty_slots(board: Board) -> tuple[str, ...]:
    """The slots a game from full storage with the ``seed`` policy leaves empty.

    Each player's first k slots, k being that player's pawns on ``board``: player 1's, then
    player 2's, in slot order (the default of :meth:`CellState.after_game` and of the sort).
    """
    return tuple(slot_name(p, k) for p in PLAYERS for k in range(1, board.count(p) + 1))


def _job_text(job: Job) -> str:
    return f"{job.pick} → {job.place} (player {job.player})"


# --------------------------------------------------------------------------- slot policies


@runtime_checkable
class SlotPolicy(Protocol):
    """Chooses the storage slot a pawn placed during a game is taken from.

    Attributes:
        name: Short identifier, used in messages (and as the key in :data:`SLOT_POLICIES`).
    """

    name: str

    def choose(
        self, full_slots: tuple[str, ...], circle: str, player: int, state: CellState
    ) -> str:
        """Picks one slot.

        Args:
            full_slots: ``player``'s slots still holding a pawn, in slot order (never empty).
            circle: The circle the pawn goes to (``c5``).
            player: The player placing the pawn (1 or 2).
            state: Where every pawn stands before this placement.

        Returns:
            One of ``full_slots``.
        """
        ...


@dataclass(frozen=True)
class SeedSlotPolicy:
    """The report's order: each player's pawns taken from s·,1, s·,2 … in turn."""

    name: str = "seed"

    def choose(
        self, full_slots: tuple[str, ...], circle: str, player: int, state: CellState
    ) -> str:
        """The lowest-numbered full slot."""
        return full_slots[0]


SEED_POLICY = SeedSlotPolicy()
"""The seed strategy's slot policy."""

SLOT_POLICIES: Mapping[str, SlotPolicy] = MappingProxyType({SEED_POLICY.name: SEED_POLICY})
"""The slot policies known by name (read-only)."""


def resolve_policy(policy: str | SlotPolicy) -> SlotPolicy:
    """The slot policy named ``policy``, or ``policy`` itself if it is a policy object.

    Raises:
        ParameterError: For an unknown name.
        ScaraTrajError: For an object without ``name`` and ``choose``.
    """
    if isinstance(policy, str):
        try:
            return SLOT_POLICIES[policy]
        except KeyError:
            raise ParameterError("slot policy", policy, sorted(SLOT_POLICIES)) from None
    if not isinstance(policy, SlotPolicy):
        raise ScaraTrajError(
            f"a slot policy needs a name and a choose() method, got {type(policy).__name__}"
        )
    return policy


# --------------------------------------------------------------------------- game


@dataclass(frozen=True)
class GameJobs:
    """A game with the robot's jobs.

    Attributes:
        game: The replayed game (every board).
        jobs: One job per move: a pawn of the mover from one of its slots to the circle.
        state: Where every pawn stands after the last move.
    """

    game: Game
    jobs: tuple[Job, ...]
    state: CellState


def place_job(
    state: CellState, circle: int, policy: str | SlotPolicy = "seed"
) -> tuple[Job, CellState]:
    """The job placing the next pawn of the player to move on a circle.

    Args:
        state: Where every pawn stands (the player to move follows from the grid counts).
        circle: Circle number, 1..n².
        policy: Slot policy, by name or as an object.

    Returns:
        The job and the state after it.

    Raises:
        InvalidMoveError: If the circle is unknown or taken, the player has no pawn left in
            storage, or the policy chooses a slot that is not one of the player's full slots.
        ParameterError: For an unknown policy name.
    """
    chooser = resolve_policy(policy)
    player = state.to_play
    target = circle_name(circle)
    full = state.full_slots(player)
    if not full:
        raise InvalidMoveError(
            f"player {player} has no pawn left in storage for {target} "
            f"({state.slots_per_player} slots per player)"
        )
    slot = chooser.choose(full, target, player, state)
    if slot not in full:
        raise InvalidMoveError(
            f"slot policy {chooser.name!r} chose {slot!r} for {target}, not one of player "
            f"{player}'s full slots ({', '.join(full)})"
        )
    job = Job(slot, target, player)
    return job, state.apply(job)


def game_with_jobs(
    work: Workcell | Cell, moves: Sequence[int], policy: str | SlotPolicy = "seed"
) -> GameJobs:
    """Replays a transcript and lists the robot's job for each move.

    Args:
        work: The workcell (or just its cell config): grid size and slots per player.
        moves: Circle numbers in play order (the game may be unfinished).
        policy: Slot policy, by name or as an object.

    Returns:
        The game, its jobs and the final state.

    Raises:
        InvalidMoveError: On an illegal move (see :func:`scara_traj.game.replay`) or a storage
            too small for the game.
        ParameterError: For an unknown policy name.
    """
    chooser = resolve_policy(policy)
    cell = _cell_of(work)
    game = replay(moves, cell.grid_size)
    state = CellState.start(cell)
    jobs = []
    for circle in game.moves:
        job, state = place_job(state, circle, chooser)
        jobs.append(job)
    return GameJobs(game, tuple(jobs), state)


def game_jobs(
    work: Workcell | Cell, moves: Sequence[int], policy: str | SlotPolicy = "seed"
) -> tuple[Job, ...]:
    """The robot's jobs for a game: each move's pawn from a slot of its player to its circle.

    Args:
        work: The workcell (or just its cell config).
        moves: Circle numbers in play order.
        policy: Slot policy, by name or as an object.

    Returns:
        One job per move.

    Raises:
        InvalidMoveError: On an illegal move or a storage too small for the game.
        ParameterError: For an unknown policy name.
    """
    return game_with_jobs(work, moves, policy).jobs


# --------------------------------------------------------------------------- sort


def sort_jobs_seed(
    work: Workcell | Cell, board: Board, empty_slots: Iterable[str] | None = None
) -> tuple[Job, ...]:
    """The report's sort: circles c1 … cN in order, each pawn to its owner's first empty slot.

    Each storage row is refilled in slot order s·,1, s·,2 … among its empty slots.

    Args:
        work: The workcell (or just its cell config).
        board: The pawns on the grid.
        empty_slots: The empty slots; by default those a ``seed`` game leaves
            (see :meth:`CellState.after_game`).

    Returns:
        One job per pawn on the board; afterwards every slot holds a pawn.

    Raises:
        InvalidMoveError: If the board and the empty slots do not fit the storage.
    """
    state = CellState.after_game(work, board, empty_slots)
    jobs = []
    for number, owner in enumerate(state.grid, 1):
        if owner:
            job = Job(circle_name(number), state.empty_slots(owner)[0], owner)
            state = state.apply(job)
            jobs.append(job)
    return tuple(jobs)


def require_sort(
    work: Workcell | Cell,
    board: Board,
    jobs: Iterable[Job],
    empty_slots: Iterable[str] | None = None,
) -> CellState:
    """Checks that a sort is feasible and complete.

    Rules: each job takes the pawn of ``job.player`` from a circle and puts it on an empty slot
    of that player; each circle holding a pawn is cleared exactly once; at the end the grid is
    empty and so every slot is full.

    Args:
        work: The workcell (or just its cell config).
        board: The pawns on the grid before the sort.
        jobs: The sort, in order.
        empty_slots: The empty slots before the sort; by default those a ``seed`` game leaves.

    Returns:
        The final state (grid empty, storage full).

    Raises:
        InvalidMoveError: Naming the first job that breaks a rule and why, or the circles
            the sort leaves occupied.
    """
    state = CellState.after_game(work, board, empty_slots)
    cleared: dict[str, int] = {}
    for index, job in enumerate(jobs, 1):
        where = f"sort job {index} ({_job_text(job)})"
        if not parse_circle_name(job.pick, len(state.grid)):
            state.owner(job.pick)  # raises for an unknown name
            raise InvalidMoveError(f"{where}: {job.pick} is not a circle of the grid")
        if job.pick in cleared:
            raise InvalidMoveError(
                f"{where}: circle {job.pick} was already cleared by sort job {cleared[job.pick]}"
            )
        if not parse_slot_name(job.place, state.slots_per_player)[0]:
            state.owner(job.place)  # raises for an unknown name
            raise InvalidMoveError(f"{where}: {job.place} is not a storage slot")
        why = state.problem(job)
        if why is not None:
            raise InvalidMoveError(f"{where}: {why}")
        state = state.apply(job)
        cleared[job.pick] = index
    left = [
        f"{circle_name(number)} (player {owner})"
        for number, owner in enumerate(state.grid, 1)
        if owner
    ]
    if left:
        raise InvalidMoveError(
            f"the sort leaves {len(left)} pawn(s) on the grid: {', '.join(left)}"
        )
    return state
