"""Rigid-body dynamics of the SCARA: a Pinocchio model and closed-form torques (the URDF:
:mod:`~scara_traj.urdf`).

Joint vectors are ``q = (J1, J2, J3, J4)`` in [rad, rad, m, rad]; generalised forces
``tau`` are in [N·m, N·m, N, N·m]. The model built from a :class:`~scara_traj.config.Robot`:

- J1 revolute about z at the robot-frame origin (J1 axis, table height), carrying ``link1``;
- J2 revolute about z at (l1, 0, 0) in the J1 frame, carrying ``link2``;
- J3 prismatic along −z at (l2, 0, h2) in the J2 frame (positive J3 moves the quill down, so
  the tool tip is at z = h2 − J3), carrying the quill: a solid cylinder on the quill axis above
  the tool (:func:`quill_cylinder`), its horizontal moments of inertia from its mass and size,
  its Izz zero (see J4);
- J4 revolute about z at the J3 origin (the tool tip), carrying the tool and the payload as a
  point mass at the tip, plus the spin inertia of quill and tool (the quill spline turns with
  J4, so its Izz belongs to the J4 body, not to J3);
- an operational frame ``tool`` at the J4 origin, i.e. the tool tip.

Only the vertical moments of inertia matter, since every rotation axis is vertical (and a
centre of mass moved along the vertical axis changes nothing either); the links' horizontal
ones are set equal to Izz to keep the inertia tensors physical. Gravity acts along
−z and loads J3 only.

The closed form (:func:`closed_form_torques`, :func:`closed_form_mass_matrix`) is the two-link
planar arm with a tip mass ``m_t = quill + tool + payload`` at distance l2 from J2 and a tip
spin inertia ``I_t = Izz_quill + Izz_tool`` rotating at J1 + J2 + J4; it works on numpy arrays
(vectorised) and on CasADi symbols, and the tests prove it equal to Pinocchio's RNEA.
Both add the joints' friction (:mod:`~scara_traj.friction`; zero unless the config gives it),
which Pinocchio's RNEA does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pinocchio itself is imported where it is used
    import pinocchio as pin

from scara_traj.config import JOINT_NAMES, Robot
from scara_traj.errors import ConfigError
from scara_traj.friction import friction_torques, smooth_friction

TOOL_FRAME = "tool"
"""Name of the tool-tip operational frame of :func:`build_model`."""

QUILL_RADIUS_M = 0.010
"""Radius of the quill [m] (estimate, docs/models.md): its horizontal inertia and its shape."""

TOOL_RADIUS_M = 0.010
"""Radius of the tool's shape in the URDF [m]: pawn-sized (the cell's pawn radius)."""

TOOL_LENGTH_M = 0.020
"""Length of the tool's shape in the URDF [m], from the tip up (a pawn-sized electromagnet)."""


# --------------------------------------------------------------------------------------------
# Inertial parameters shared by the Pinocchio model, the URDF and the closed form


@dataclass(frozen=True)
class _Body:
    """One rigid body of the chain: mass [kg], COM in its joint frame [m], diagonal inertia
    about the COM [kg·m²]."""

    mass_kg: float
    com_m: tuple[float, float, float]
    inertia_kgm2: tuple[float, float, float]


def _check_payload(payload_kg: float) -> float:
    try:
        value = float(payload_kg)
    except (TypeError, ValueError) as err:
        raise ConfigError(
            "payload", "payload_kg", f"must be a number (got {payload_kg!r})"
        ) from err
    if not math.isfinite(value) or value < 0:
        raise ConfigError("payload", "payload_kg", f"must be a finite number >= 0 (got {value!r})")
    return value


def _link_section_m(robot: Robot) -> tuple[float, float]:
    """(width, thickness) of the links' box shapes in the URDF [m], sized from l1 + l2."""
    width = 0.25 * (robot.geometry.l1_m + robot.geometry.l2_m)
    return width, 0.5 * width


def quill_cylinder(robot: Robot) -> tuple[float, float, float]:
    """The quill as a solid cylinder in the J3 frame (origin at the tool tip).

    It stands on the tool (:data:`TOOL_LENGTH_M`) and is the J3 stroke plus the link thickness
    long, so that it passes through ``link2`` over the whole stroke.

    Returns:
        (radius, length, height of its centre above the tool tip), all in [m].
    """
    lim = robot.limits
    stroke = float(lim.position_max[2] - lim.position_min[2])
    length = stroke + _link_section_m(robot)[1]
    return QUILL_RADIUS_M, length, TOOL_LENGTH_M + 0.5 * length


def _bodies(robot: Robot, payload_kg: float) -> tuple[_Body, _Body, _Body, _Body]:
    """The bodies carried by J1..J4 (see the module docstring)."""
    payload = _check_payload(payload_kg)
    l1, l2 = robot.link1, robot.link2
    spin = robot.quill.izz_kgm2 + robot.tool.izz_kgm2
    radius, length, centre = quill_cylinder(robot)
    m_quill = robot.quill.mass_kg
    i_horizontal = m_quill * (3.0 * radius**2 + length**2) / 12.0  # solid cylinder, transverse
    return (
        _Body(l1.mass_kg, (l1.com_m, 0.0, l1.com_z_m), (l1.izz_kgm2,) * 3),
        _Body(l2.mass_kg, (l2.com_m, 0.0, l2.com_z_m), (l2.izz_kgm2,) * 3),
        _Body(m_quill, (0.0, 0.0, centre), (i_horizontal, i_horizontal, 0.0)),
        _Body(robot.tool.mass_kg + payload, (0.0, 0.0, 0.0), (spin,) * 3),
    )


def _joint_origins(robot: Robot) -> tuple[tuple[float, float, float], ...]:
    """Origin of each joint frame in its parent joint frame [m] (J1 in the robot frame)."""
    g = robot.geometry
    return ((0.0, 0.0, 0.0), (g.l1_m, 0.0, 0.0), (g.l2_m, 0.0, g.h2_m), (0.0, 0.0, 0.0))


def _pin_inertia(body: _Body) -> pin.Inertia:
    import pinocchio as pin

    return pin.Inertia(body.mass_kg, np.array(body.com_m), np.diag(body.inertia_kgm2))


# --------------------------------------------------------------------------------------------
# Pinocchio model


def build_model(robot: Robot, payload_kg: float = 0.0) -> pin.Model:
    """Build the Pinocchio model of a robot carrying a payload at the tool tip.

    Args:
        robot: Geometry, limits and inertia (from its config).
        payload_kg: Payload mass at the tool tip in [kg] (point mass), >= 0.

    Returns:
        A model with joints J1..J4 (``nq == nv == 4``, neutral configuration zero), position,
        velocity and effort limits from ``robot.limits``, gravity (0, 0, −g) in [m/s²] and an
        operational frame ``tool`` at the tool tip.

    Raises:
        ConfigError: if ``payload_kg`` is negative or not finite.
    """
    import pinocchio as pin

    bodies = _bodies(robot, payload_kg)
    lim = robot.limits
    joint_models = (
        pin.JointModelRZ(),
        pin.JointModelRZ(),
        pin.JointModelPrismaticUnaligned(np.array([0.0, 0.0, -1.0])),
        pin.JointModelRZ(),
    )
    model = pin.Model()
    model.name = robot.name
    parent = 0
    for i, (name, jmodel, origin, body) in enumerate(
        zip(JOINT_NAMES, joint_models, _joint_origins(robot), bodies, strict=True)
    ):
        placement = pin.SE3(np.eye(3), np.array(origin))
        parent = model.addJoint(
            parent,
            jmodel,
            placement,
            name,
            np.array([lim.effort[i]]),
            np.array([lim.velocity[i]]),
            np.array([lim.position_min[i]]),
            np.array([lim.position_max[i]]),
        )
        model.appendBodyToJoint(parent, _pin_inertia(body), pin.SE3.Identity())
    model.addFrame(pin.Frame(TOOL_FRAME, parent, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    model.gravity = pin.Motion(np.array([0.0, 0.0, -robot.gravity_m_s2]), np.zeros(3))
    return model


def _as_states(*arrays: Any) -> tuple[tuple[np.ndarray, ...], bool]:
    """Arrays of shape (4,) or (n, 4) → (n, 4) float arrays, and whether the input was one."""
    out = [np.asarray(a, dtype=float) for a in arrays]
    shape = out[0].shape
    for a in out:
        if a.shape != shape or a.ndim not in (1, 2) or a.shape[-1] != 4:
            raise ValueError(
                f"joint arrays must all have shape (4,) or (n, 4) (got {[x.shape for x in out]})"
            )
    single = out[0].ndim == 1
    return tuple(np.atleast_2d(a) for a in out), single


@dataclass(frozen=True, eq=False)
class Dynamics:
    """The Pinocchio model of one robot with one payload, and its workspace.

    Build one per (robot, payload) and reuse it: the model is built once, in the constructor.
    The methods reuse one ``pinocchio.Data``, so an instance must not be shared across threads.

    Attributes:
        robot: The robot.
        payload_kg: Payload at the tool tip in [kg].
        model: The Pinocchio model (:func:`build_model`).
        data: Its Pinocchio data (workspace).
    """

    robot: Robot
    payload_kg: float = 0.0
    model: pin.Model = field(init=False, repr=False)
    data: pin.Data = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "payload_kg", _check_payload(self.payload_kg))
        model = build_model(self.robot, self.payload_kg)
        object.__setattr__(self, "model", model)
        object.__setattr__(self, "data", model.createData())

    @property
    def tool_frame_id(self) -> int:
        """Index of the ``tool`` frame in :attr:`model`."""
        return int(self.model.getFrameId(TOOL_FRAME))

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> np.ndarray:
        """Joint torques/forces by Pinocchio's RNEA, gravity and friction included (the
        friction's exact sign: :func:`~scara_traj.friction.friction_torques`).

        Args:
            q: Positions, shape (4,) or (n, 4), in [rad, rad, m, rad].
            qd: Velocities, same shape, in [rad/s, rad/s, m/s, rad/s].
            qdd: Accelerations, same shape, in [rad/s², rad/s², m/s², rad/s²].

        Returns:
            Generalised forces, same shape, in [N·m, N·m, N, N·m].

        Raises:
            ValueError: if the shapes differ or are not (4,) / (n, 4).
        """
        import pinocchio as pin

        (qs, vs, as_), single = _as_states(q, qd, qdd)
        tau = np.empty_like(qs)
        for k in range(qs.shape[0]):
            tau[k] = pin.rnea(self.model, self.data, qs[k], vs[k], as_[k])
        tau += friction_torques(self.robot.friction, vs, as_)
        return tau[0] if single else tau

    def gravity_torques(self, q: Any) -> np.ndarray:
        """Generalised gravity forces g(q), shape (4,) or (n, 4), in [N·m, N·m, N, N·m].

        These are the forces that hold the robot at rest (J3: negative, i.e. upward).
        """
        import pinocchio as pin

        (qs,), single = _as_states(q)
        tau = np.empty_like(qs)
        for k in range(qs.shape[0]):
            tau[k] = pin.computeGeneralizedGravity(self.model, self.data, qs[k])
        return tau[0] if single else tau

    def mass_matrix(self, q: Any) -> np.ndarray:
        """Joint-space mass matrix M(q), shape (4, 4) or (n, 4, 4), in SI units.

        Units: [kg·m²] for the revolute rows/columns, [kg] for J3, [kg·m] for cross terms.
        """
        import pinocchio as pin

        (qs,), single = _as_states(q)
        out = np.empty((qs.shape[0], 4, 4))
        for k in range(qs.shape[0]):
            m = pin.crba(self.model, self.data, qs[k])
            out[k] = np.triu(m) + np.triu(m, 1).T
        return out[0] if single else out

    def tool_position(self, q: Any) -> np.ndarray:
        """Tool-tip position in the robot frame by Pinocchio, shape (3,) or (n, 3), in [m]."""
        import pinocchio as pin

        (qs,), single = _as_states(q)
        fid = self.tool_frame_id
        out = np.empty((qs.shape[0], 3))
        for k in range(qs.shape[0]):
            pin.framesForwardKinematics(self.model, self.data, qs[k])
            out[k] = self.data.oMf[fid].translation
        return out[0] if single else out


# --------------------------------------------------------------------------------------------
# Closed form, numpy or CasADi


def _is_casadi(*xs: Any) -> bool:
    return any(type(x).__module__.startswith("casadi") for x in xs)


def _split(*xs: Any) -> tuple[Any, list[list[Any]]]:
    """(math module, per-argument lists of the 4 joint components)."""
    if _is_casadi(*xs):
        import casadi

        cols = []
        for x in xs:
            shape = x.shape if hasattr(x, "shape") else (len(x), 1)
            if tuple(shape) not in ((4, 1), (1, 4)):
                raise ValueError(f"CasADi joint vectors must have 4 elements (got {shape})")
            cols.append([x[i] for i in range(4)])
        return casadi, cols
    return np, [[a[..., i] for i in range(4)] for a in _joint_arrays(*xs)]


def _joint_arrays(*xs: Any) -> list[np.ndarray]:
    """The numpy arguments as float arrays of one shape (..., 4)."""
    arrays = [np.asarray(x, dtype=float) for x in xs]
    shape = arrays[0].shape
    for a in arrays:
        if a.shape != shape or a.ndim < 1 or a.shape[-1] != 4:
            raise ValueError(
                f"joint arrays must all have shape (..., 4) (got {[x.shape for x in arrays]})"
            )
    return arrays


def _coefficients(robot: Robot, payload_kg: float) -> dict[str, float]:
    """Lumped inertial parameters of the closed form [kg], [m], [kg·m²]."""
    payload = _check_payload(payload_kg)
    l1, l2 = robot.geometry.l1_m, robot.geometry.l2_m
    m1, r1, i1 = robot.link1.mass_kg, robot.link1.com_m, robot.link1.izz_kgm2
    m2, r2, i2 = robot.link2.mass_kg, robot.link2.com_m, robot.link2.izz_kgm2
    mt = robot.quill.mass_kg + robot.tool.mass_kg + payload
    it = robot.quill.izz_kgm2 + robot.tool.izz_kgm2
    return {
        # M22 (constant), M11 = a + 2 b c2, M12 = M22 + b c2, h = b s2
        "m22": i2 + m2 * r2 * r2 + mt * l2 * l2 + it,
        "m11": i1 + m1 * r1 * r1 + i2 + m2 * (l1 * l1 + r2 * r2) + mt * (l1 * l1 + l2 * l2) + it,
        "b": l1 * (m2 * r2 + mt * l2),
        "mt": mt,
        "it": it,
        "g": robot.gravity_m_s2,
    }


def _mass_entries(k: dict[str, float], c2: Any) -> tuple[Any, Any, Any, Any, Any]:
    """(M11, M12, M22, M33, M44) — and M14 = M24 = M44, other off-diagonals zero."""
    m11 = k["m11"] + 2.0 * k["b"] * c2
    m12 = k["m22"] + k["b"] * c2
    return m11, m12, k["m22"], k["mt"], k["it"]


def closed_form_mass_matrix(robot: Robot, q: Any, payload_kg: float = 0.0) -> Any:
    """Joint-space mass matrix M(q) in closed form.

    Args:
        robot: Geometry and inertia.
        q: Positions in [rad, rad, m, rad]: a numpy-compatible array of shape (..., 4), or a
            CasADi vector of length 4.
        payload_kg: Payload at the tool tip in [kg].

    Returns:
        numpy array of shape (..., 4, 4), or a 4×4 CasADi matrix. Units as
        :meth:`Dynamics.mass_matrix`.

    Raises:
        ConfigError: for a negative payload. ValueError: for a badly shaped ``q``.
    """
    m, (qq,) = _split(q)
    k = _coefficients(robot, payload_kg)
    m11, m12, m22, m33, m44 = _mass_entries(k, m.cos(qq[1]))
    if m is np:
        shape = np.shape(qq[0])
        full = [np.broadcast_to(np.asarray(v, dtype=float), shape) for v in (m11, m12)]
        m11, m12 = full
        mat = np.zeros((*shape, 4, 4))
        mat[..., 0, 0] = m11
        mat[..., 0, 1] = mat[..., 1, 0] = m12
        mat[..., 1, 1] = m22
        mat[..., 2, 2] = m33
        mat[..., 3, 3] = m44
        mat[..., 0, 3] = mat[..., 3, 0] = m44
        mat[..., 1, 3] = mat[..., 3, 1] = m44
        return mat
    z = 0.0
    return m.vertcat(
        m.horzcat(m11, m12, z, m44),
        m.horzcat(m12, m22, z, m44),
        m.horzcat(z, z, m33, z),
        m.horzcat(m44, m44, z, m44),
    )


def closed_form_torques(
    robot: Robot, q: Any, qd: Any, qdd: Any, payload_kg: float | np.ndarray = 0.0
) -> Any:
    """Inverse dynamics tau = M(q) q̈ + C(q, q̇) q̇ + g(q) in closed form, gravity included.

    With ``b = l1 (m2 r2 + m_t l2)``, ``h = b sin J2``::

        tau1 = M11 q̈1 + M12 q̈2 + I_t q̈4 − h (2 q̇1 q̇2 + q̇2²)
        tau2 = M12 q̈1 + M22 q̈2 + I_t q̈4 + h q̇1²
        tau3 = m_t (q̈3 − g)            (J3 positive down: holding the quill needs tau3 < 0)
        tau4 = I_t (q̈1 + q̈2 + q̈4)

    plus each joint's friction (:mod:`~scara_traj.friction`): on numpy arrays with the exact
    sign, on CasADi symbols with the smooth ``tanh`` sign.

    Args:
        robot: Geometry, inertia and gravity.
        q: Positions in [rad, rad, m, rad]: numpy-compatible, shape (..., 4), or a CasADi
            (SX/MX/DM) vector of length 4.
        qd: Velocities, same kind and shape, in [rad/s, rad/s, m/s, rad/s].
        qdd: Accelerations, same kind and shape, in [rad/s², rad/s², m/s², rad/s²].
        payload_kg: Payload at the tool tip in [kg]; for numpy inputs also one payload per
            state, shape (...) (the torques of each state those of its own payload, equal
            to the last bit to a call per payload).

    Returns:
        Generalised forces in [N·m, N·m, N, N·m]: numpy array of shape (..., 4), or a 4×1
        CasADi column (``casadi.vertcat``) when any input is a CasADi object.

    Raises:
        ConfigError: for a negative payload. ValueError: for badly shaped inputs.
    """
    if not _is_casadi(q, qd, qdd):
        return _numpy_torques(robot, *_joint_arrays(q, qd, qdd), payload_kg)
    m, (qq, v, a) = _split(q, qd, qdd)
    k = _coefficients(robot, payload_kg)
    c2, s2 = m.cos(qq[1]), m.sin(qq[1])
    m11, m12, m22, m33, m44 = _mass_entries(k, c2)
    h = k["b"] * s2
    tau1 = m11 * a[0] + m12 * a[1] + m44 * a[3] - h * (2.0 * v[0] * v[1] + v[1] * v[1])
    tau2 = m12 * a[0] + m22 * a[1] + m44 * a[3] + h * v[0] * v[0]
    tau3 = m33 * (a[2] - k["g"])
    tau4 = m44 * (a[0] + a[1] + a[3])
    f = smooth_friction(robot.friction, v, m) if robot.friction.any else [0.0] * 4
    return m.vertcat(tau1 + f[0], tau2 + f[1], tau3 + f[2], tau4 + f[3])


def _payload_coefficients(robot: Robot, payload_kg: float | np.ndarray, shape: tuple) -> dict:
    """:func:`_coefficients` of one payload, or of one payload per state (arrays of
    ``shape`` for the entries that depend on it)."""
    if np.ndim(payload_kg) == 0:
        return _coefficients(robot, payload_kg)
    pay = np.asarray(payload_kg, dtype=float)
    if pay.shape != shape:
        raise ValueError(f"payload_kg must be one number or shape {shape} (got {pay.shape})")
    values, index = np.unique(pay, return_inverse=True)
    per = [_coefficients(robot, float(p)) for p in values]
    if len(per) == 1:
        return per[0]
    return {key: np.array([c[key] for c in per])[index] for key in per[0]}


def _numpy_torques(
    robot: Robot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, payload_kg: float | np.ndarray
) -> np.ndarray:
    """:func:`closed_form_torques` of numpy arrays of one shape (..., 4)."""
    k = _payload_coefficients(robot, payload_kg, q.shape[:-1])
    q1 = q[..., 1]
    v0, v1 = qd[..., 0], qd[..., 1]
    a0, a1, a2, a3 = qdd[..., 0], qdd[..., 1], qdd[..., 2], qdd[..., 3]
    c2, s2 = np.cos(q1), np.sin(q1)
    m11, m12, m22, m33, m44 = _mass_entries(k, c2)
    h = k["b"] * s2
    tau = np.empty(q.shape)
    tau[..., 0] = m11 * a0 + m12 * a1 + m44 * a3 - h * (2.0 * v0 * v1 + v1 * v1)
    tau[..., 1] = m12 * a0 + m22 * a1 + m44 * a3 + h * v0 * v0
    tau[..., 2] = m33 * (a2 - k["g"])
    tau[..., 3] = m44 * (a0 + a1 + a3)
    friction = robot.friction
    if friction.viscous.any() or friction.coulomb.any():  # friction.any, coefficients >= 0
        tau = tau + friction_torques(friction, qd, qdd)
    return tau
