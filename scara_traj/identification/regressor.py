"""The joint torque regressor and the robot's base parameters.

Joint torques are linear in the bodies' inertial parameters and the joints' friction::

    tau = Y(q, q̇, q̈) θ,   Y = [Pinocchio's computeJointTorqueRegressor | friction columns]

with θ the 10 dynamic parameters of each of the four bodies in Pinocchio's order (m, m·c,
inertia about the joint-frame origin) followed by the 8 friction parameters
(:data:`~scara_traj.friction.FRICTION_PARAMETERS`). Many columns of Y are zero or linear
combinations of others (every axis is vertical), so θ cannot be measured, only the **base
parameters** β = θ_i + K θ_d: the independent columns i of Y found by a QR decomposition with
column pivoting of Y stacked over random states, K = R_ii⁻¹ R_id (Gautier's numerical method).

The robot config describes each body by fewer numbers (:data:`CONFIG_PARAMETERS`: links by
mass, centre of mass along the link and Izz; quill and tool by mass and Izz) and has no lateral
centre of mass; the base parameters such a config cannot make nonzero (:attr:`BaseParameters.fixed`)
are not estimated.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pinocchio itself is imported where it is used
    import pinocchio as pin

from scara_traj.config import JOINT_NAMES, JointFriction, Robot
from scara_traj.dynamics import _bodies, build_model
from scara_traj.friction import FRICTION_PARAMETERS, friction_regressor

BODY_PARAMETERS: tuple[str, ...] = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
"""Pinocchio's dynamic parameters of a body (``Inertia.toDynamicParameters``), suffixed 1..4."""

FULL_PARAMETERS: tuple[str, ...] = (
    tuple(f"{p}{b}" for b in range(1, 5) for p in BODY_PARAMETERS) + FRICTION_PARAMETERS
)
"""Names of the 48 columns of :func:`full_regressor`."""

PAYLOAD_COLUMN = FULL_PARAMETERS.index("m4")
"""The column whose parameter a payload at the tool tip adds to (the J4 body's mass)."""

CONFIG_PARAMETERS: tuple[str, ...] = (
    "link1.mass_kg",
    "link1.com_m",
    "link1.izz_kgm2",
    "link2.mass_kg",
    "link2.com_m",
    "link2.izz_kgm2",
    "quill.mass_kg",
    "quill.izz_kgm2",
    "tool.mass_kg",
    "tool.izz_kgm2",
    *(f"{j}.viscous_friction" for j in JOINT_NAMES),
    *(f"{j}.coulomb_friction" for j in JOINT_NAMES),
)
"""The robot config's values that identification estimates, in the order of
:func:`config_values` (units those of the config keys)."""

_RANK_TOL = 1e-8
_SAMPLES = 120


def full_parameters(robot: Robot) -> np.ndarray:
    """θ of ``robot`` without payload, shape (48,), in the order of :data:`FULL_PARAMETERS`
    (the bodies of :func:`~scara_traj.dynamics.build_model`, as its model holds them)."""
    import pinocchio as pin

    inertial = [
        pin.Inertia(b.mass_kg, np.array(b.com_m), np.diag(b.inertia_kgm2)).toDynamicParameters()
        for b in _bodies(robot, 0.0)
    ]
    return np.concatenate([*inertial, robot.friction.viscous, robot.friction.coulomb])


def full_regressor(model: pin.Model, q: Any, qd: Any, qdd: Any) -> np.ndarray:
    """Y of :data:`FULL_PARAMETERS` at states of shape (n, 4): shape (n, 4, 48).

    ``model`` is :func:`~scara_traj.dynamics.build_model`'s (the regressor depends only on its
    kinematics); the friction columns take the exact sign
    (:func:`~scara_traj.friction.motion_sign`).
    """
    import pinocchio as pin

    qs, vs, as_ = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
    data = model.createData()
    out = np.empty((len(qs), 4, len(FULL_PARAMETERS)))
    for k in range(len(qs)):
        out[k, :, :40] = pin.computeJointTorqueRegressor(model, data, qs[k], vs[k], as_[k])
    out[:, :, 40:] = friction_regressor(vs, as_)
    return out


def config_values(robot: Robot) -> np.ndarray:
    """The values of :data:`CONFIG_PARAMETERS` in ``robot``, shape (18,)."""
    l1, l2, qu, to = robot.link1, robot.link2, robot.quill, robot.tool
    inertial = [l1.mass_kg, l1.com_m, l1.izz_kgm2, l2.mass_kg, l2.com_m, l2.izz_kgm2]
    inertial += [qu.mass_kg, qu.izz_kgm2, to.mass_kg, to.izz_kgm2]
    return np.concatenate([inertial, robot.friction.viscous, robot.friction.coulomb])


def with_config_values(robot: Robot, values: Any) -> Robot:
    """``robot`` with the values of :data:`CONFIG_PARAMETERS` replaced by ``values`` (18,)."""
    v = [float(x) for x in values]
    return replace(
        robot,
        link1=replace(robot.link1, mass_kg=v[0], com_m=v[1], izz_kgm2=v[2]),
        link2=replace(robot.link2, mass_kg=v[3], com_m=v[4], izz_kgm2=v[5]),
        quill=replace(robot.quill, mass_kg=v[6], izz_kgm2=v[7]),
        tool=replace(robot.tool, mass_kg=v[8], izz_kgm2=v[9]),
        friction=JointFriction(np.array(v[10:14]), np.array(v[14:18])),
    )


def config_bounds(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Physical bounds of :data:`CONFIG_PARAMETERS`: masses and the links' Izz > 0, the tip
    bodies' Izz and friction >= 0, each centre of mass on its link (0 … its length) [SI]."""
    tiny = 1e-9
    lo = np.array([tiny, 0.0, tiny, tiny, 0.0, tiny, tiny, 0.0, tiny, 0.0] + [0.0] * 8)
    hi = np.array(
        [1000, robot.geometry.l1_m, 100, 1000, robot.geometry.l2_m, 100, 100, 10, 100, 10]
        + [1e4] * 8,
        dtype=float,
    )
    return lo, hi


@dataclass(frozen=True, eq=False)
class BaseParameters:
    """The base parameters of a robot's geometry (:func:`base_parameters`).

    Attributes:
        robot: The robot whose kinematics define them (its inertia does not matter).
        independent: Indices into :data:`FULL_PARAMETERS` of the independent columns, (p,).
        dependent: Indices of the other columns, (d,).
        k: β = θ[independent] + k @ θ[dependent], shape (p, d).
        estimated: Mask (p,) of the base parameters a robot config can make nonzero; the
            others (:attr:`fixed`) are zero for every config and left out of the estimate.
    """

    robot: Robot
    independent: np.ndarray
    dependent: np.ndarray
    k: np.ndarray
    estimated: np.ndarray
    model: pin.Model = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "model", build_model(self.robot))

    @property
    def names(self) -> tuple[str, ...]:
        """Short names of the estimated base parameters: the leading column's, with ``R``
        (regrouped) when others are folded into it (``Izz1R``)."""
        out = []
        for i, col in enumerate(self.independent):
            if not self.estimated[i]:
                continue
            folded = np.any(np.abs(self.k[i]) > 1e-12)
            out.append(FULL_PARAMETERS[col] + ("R" if folded else ""))
        return tuple(out)

    @property
    def fixed(self) -> tuple[str, ...]:
        """Names of the base parameters every robot config leaves at zero."""
        return tuple(
            FULL_PARAMETERS[c]
            for c, e in zip(self.independent, self.estimated, strict=True)
            if not e
        )

    def combination(self, name: str) -> str:
        """The base parameter ``name`` as its combination of body parameters (SI units)."""
        i = [n for n in self.names].index(name)
        row = np.flatnonzero(self.estimated)[i]
        terms = [FULL_PARAMETERS[self.independent[row]]]
        for j, c in enumerate(self.dependent):
            if abs(self.k[row, j]) > 1e-12:
                terms.append(f"{self.k[row, j]:.6g} {FULL_PARAMETERS[c]}")
        return " + ".join(terms)

    def of_full(self, theta: np.ndarray) -> np.ndarray:
        """The estimated base parameters of full parameters θ (48,) or (n, 48)."""
        t = np.asarray(theta, dtype=float)
        beta = t[..., self.independent] + t[..., self.dependent] @ self.k.T
        return beta[..., self.estimated]

    def of_robot(self, robot: Robot) -> np.ndarray:
        """The estimated base parameters of a robot config (no payload)."""
        return self.of_full(full_parameters(robot))

    def regressor(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """The base regressor at states (n, 4): shape (n, 4, p) over :attr:`names`."""
        full = full_regressor(self.model, q, qd, qdd)
        return full[:, :, self.independent[self.estimated]]

    def payload_columns(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """The torques (n, 4) of a 1 kg payload at the tool tip (the ``m4`` column)."""
        full = full_regressor(self.model, q, qd, qdd)
        return full[:, :, PAYLOAD_COLUMN]


def base_parameters(robot: Robot, seed: int = 0) -> BaseParameters:
    """The base parameters of ``robot``'s kinematics, by the pivoted QR of the regressor
    stacked over random states inside the joint ranges.

    Args:
        robot: The robot (geometry and joint ranges).
        seed: Seed of the random states.
    """
    rng = np.random.default_rng(seed)
    lim = robot.limits
    q = rng.uniform(lim.position_min, lim.position_max, (_SAMPLES, 4))
    qd = rng.uniform(-1, 1, (_SAMPLES, 4)) * lim.velocity
    qdd = rng.uniform(-1, 1, (_SAMPLES, 4)) * lim.acceleration
    raw = full_regressor(build_model(robot), q, qd, qdd).reshape(-1, len(FULL_PARAMETERS))
    norms = np.linalg.norm(raw, axis=0)
    y = raw / np.maximum(norms, 1e-300)  # columns scaled to 1: no unit outweighs another
    import scipy.linalg  # (scipy on first use: the CLI starts without it)

    _, r, perm = scipy.linalg.qr(y, mode="economic", pivoting=True)
    diag = np.abs(np.diag(r))
    rank = int(np.sum(diag > _RANK_TOL * diag[0]))
    independent, dependent = perm[:rank], perm[rank:]
    k_scaled = scipy.linalg.solve_triangular(r[:rank, :rank], r[:rank, rank:])
    # undo the column scaling: β_i = θ_i + Σ k_ij θ_j in the parameters' own units
    k = k_scaled * norms[dependent][None, :] / norms[independent][:, None]
    k[np.abs(k) < 1e-12] = 0.0
    order = np.argsort(independent)
    independent, k = independent[order], k[order]
    # A base parameter is estimated when some config makes it nonzero (random configs).
    probe = BaseParameters(robot, independent, dependent, k, np.ones(rank, dtype=bool))
    _, hi = config_bounds(robot)
    prior = config_values(robot)
    top = np.minimum(hi, 2 * prior + 0.01)
    vals = [
        probe.of_robot(with_config_values(robot, rng.uniform(0.5 * prior, top))) for _ in range(4)
    ]
    estimated = np.max(np.abs(np.array(vals)), axis=0) > 1e-12
    return BaseParameters(robot, independent, dependent, k, estimated)


__all__ = [
    "BODY_PARAMETERS",
    "CONFIG_PARAMETERS",
    "FULL_PARAMETERS",
    "PAYLOAD_COLUMN",
    "BaseParameters",
    "base_parameters",
    "config_bounds",
    "config_values",
    "full_parameters",
    "full_regressor",
    "with_config_values",
]
