"""Closed-form SCARA kinematics (docs/models.md, report eq. 5–7)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hyp import examples
from hypothesis import example, given, settings
from hypothesis import strategies as st

from scara_traj.config import Geometry
from scara_traj.errors import UnreachableError
from scara_traj.kinematics import (
    forward,
    forward_xy,
    inverse,
    joint_margins,
    require_joint_ranges,
    tool_xy_acceleration,
)

GEO = Geometry(l1_m=0.125, l2_m=0.225, h2_m=0.180)
L1, L2, H2 = GEO.l1_m, GEO.l2_m, GEO.h2_m
TOL = 1e-9
HALF_PI = math.pi / 2


def wrap(a):
    """Angle(s) to (−π, π]."""
    return np.arctan2(np.sin(a), np.cos(a))


def assert_same_joints(q_got, q_want, tol=TOL):
    """J2, J3 exactly; J1 and J4 modulo 2π (J1 is wrapped by inverse, J4 follows it)."""
    q_got, q_want = np.asarray(q_got), np.asarray(q_want)
    np.testing.assert_allclose(q_got[..., 1:3], q_want[..., 1:3], rtol=0, atol=tol)
    np.testing.assert_allclose(wrap(q_got[..., 0] - q_want[..., 0]), 0, rtol=0, atol=tol)
    np.testing.assert_allclose(wrap(q_got[..., 3] - q_want[..., 3]), 0, rtol=0, atol=tol)


# --------------------------------------------------------------------------- hand-computed FK


@pytest.mark.parametrize(
    ("q", "pose"),
    [
        ((0, 0, 0, 0), (L1 + L2, 0, H2, 0)),
        ((HALF_PI, 0, 0, 0), (0, L1 + L2, H2, HALF_PI)),
        ((0, HALF_PI, 0, 0), (L1, L2, H2, HALF_PI)),
        ((0, 0, 0.1, 0), (L1 + L2, 0, H2 - 0.1, 0)),
        ((HALF_PI, -HALF_PI, 0, 0), (L2, L1, H2, 0)),
        ((math.pi, 0, 0.05, 0), (-(L1 + L2), 0, H2 - 0.05, math.pi)),
        ((0, math.pi, 0, 0), (L1 - L2, 0, H2, math.pi)),
        ((-HALF_PI, 0, 0, 0), (0, -(L1 + L2), H2, -HALF_PI)),
        (
            (0.3, -0.5, 0.0, 1.1),
            (
                L1 * math.cos(0.3) + L2 * math.cos(-0.2),
                L1 * math.sin(0.3) + L2 * math.sin(-0.2),
                H2,
                0.9,
            ),
        ),
    ],
)
def test_forward_hand_computed(q, pose):
    np.testing.assert_allclose(forward(GEO, q), pose, rtol=0, atol=1e-15)


def test_forward_j4_changes_only_theta():
    a = forward(GEO, [0.4, 0.7, 0.02, 0.0])
    b = forward(GEO, [0.4, 0.7, 0.02, 1.3])
    np.testing.assert_array_equal(a[:3], b[:3])
    assert b[3] - a[3] == pytest.approx(1.3, abs=1e-15)


def test_forward_uses_the_geometry():
    geo = Geometry(l1_m=0.325, l2_m=0.275, h2_m=0.190)
    np.testing.assert_allclose(
        forward(geo, [0, HALF_PI, 0.01, 0]), [0.325, 0.275, 0.18, HALF_PI], atol=1e-15
    )


def test_forward_xy_matches_forward():
    rng = np.random.default_rng(1)
    q = rng.uniform(-3, 3, size=(50, 4))
    x, y = forward_xy(GEO, q[:, 0], q[:, 1])
    p = forward(GEO, q)
    np.testing.assert_allclose(x, p[:, 0], atol=1e-15)
    np.testing.assert_allclose(y, p[:, 1], atol=1e-15)


# --------------------------------------------------------------------------- hand-computed IK


def test_inverse_hand_computed():
    # (l1, l2) is reached lefty with J1 = 0, J2 = 90°; righty with J1 = 90° - ..., J2 < 0.
    q = inverse(GEO, [L1, L2, H2 - 0.1, 0.5], "lefty")
    np.testing.assert_allclose(q, [0, HALF_PI, 0.1, 0.5 - HALF_PI], atol=1e-12)
    q = inverse(GEO, [L2, L1, H2, 0.0], "righty")
    np.testing.assert_allclose(q, [HALF_PI, -HALF_PI, 0, 0], atol=1e-12)


def test_inverse_stretched_and_folded():
    # at the outer boundary, both arm configurations collapse onto J2 = 0
    for arm in ("lefty", "righty"):
        q = inverse(GEO, [0, L1 + L2, H2, 0], arm)
        np.testing.assert_allclose(q, [HALF_PI, 0, 0, -HALF_PI], atol=1e-6)
    q = inverse(GEO, [L2 - L1, 0, H2, 0], "lefty")  # folded: J2 = ±π
    np.testing.assert_allclose(forward(GEO, q), [L2 - L1, 0, H2, 0], atol=1e-9)
    assert abs(q[1]) == pytest.approx(math.pi, abs=1e-6)


def test_inverse_j1_wrapped():
    rng = np.random.default_rng(2)
    r = rng.uniform(0.11, 0.34, 200)
    phi = rng.uniform(-math.pi, math.pi, 200)
    poses = np.stack([r * np.cos(phi), r * np.sin(phi), np.full(200, 0.1), np.zeros(200)], -1)
    for arm in ("lefty", "righty"):
        q = inverse(GEO, poses, arm)
        assert np.all(q[:, 0] > -math.pi) and np.all(q[:, 0] <= math.pi)


# --------------------------------------------------------------------------- round trips

J1S = st.floats(-math.pi + 1e-9, math.pi)
J2S = st.floats(0.05, math.pi - 0.05)
J3S = st.floats(0.0, 0.2)
J4S = st.floats(-2 * math.pi, 2 * math.pi)
EPS = 1e-4
RADIUS = st.floats(abs(L1 - L2) + EPS, L1 + L2 - EPS)
ANGLE = st.floats(-math.pi, math.pi)
ZS = st.floats(-0.05, 0.3)


@settings(max_examples=examples(300), deadline=None)
@given(j1=J1S, j2=J2S, j3=J3S, j4=J4S, arm=st.sampled_from(["lefty", "righty"]))
@example(j1=3.1415926535897927, j2=2.5625, j3=0.0, j4=0.0, arm="lefty")  # came back as −π, 2π
@example(j1=math.pi, j2=1.0, j3=0.1, j4=0.0, arm="righty")
def test_ik_of_fk_is_identity(j1, j2, j3, j4, arm):
    """J1 in (−π, π] comes back as given, and so J4 (no 2π shift between them)."""
    if arm == "righty":
        j2 = -j2
    q = np.array([j1, j2, j3, j4])
    back = inverse(GEO, forward(GEO, q), arm)
    assert -math.pi < back[0] <= math.pi
    np.testing.assert_allclose(back, q, rtol=0, atol=TOL)


@pytest.mark.parametrize("arm", ["lefty", "righty"])
@pytest.mark.parametrize(
    "j1", [math.pi, math.nextafter(math.pi, 0.0), -math.pi + 1e-9, 0.0, -0.0, math.pi / 2]
)
def test_ik_j1_boundaries(j1, arm):
    """On and next to the ±π boundary J1 stays in (−π, π] and J4 keeps its value."""
    j2 = 1.2 if arm == "lefty" else -1.2
    q = np.array([j1, j2, 0.05, 0.0])
    back = inverse(GEO, forward(GEO, q), arm)
    assert -math.pi < back[0] <= math.pi
    np.testing.assert_allclose(back, q, rtol=0, atol=TOL)


def test_ik_exactly_minus_pi_is_reported_as_pi():
    """J1 = −π is outside (−π, π]: the same pose comes back with J1 = π, J4 shifted by 2π
    so that θ = J1 + J2 + J4 is kept."""
    q = np.array([-math.pi, 1.0, 0.05, 0.3])
    back = inverse(GEO, forward(GEO, q), "lefty")
    assert back[0] == pytest.approx(math.pi, abs=TOL)
    assert back[3] == pytest.approx(0.3 - 2 * math.pi, abs=TOL)
    np.testing.assert_allclose(forward(GEO, back), forward(GEO, q), rtol=0, atol=TOL)


@settings(max_examples=examples(300), deadline=None)
@given(
    r=RADIUS,
    phi=ANGLE,
    z=ZS,
    theta=st.floats(-math.pi, math.pi),
    arm=st.sampled_from(["lefty", "righty"]),
)
def test_fk_of_ik_is_identity(r, phi, z, theta, arm):
    pose = np.array([r * math.cos(phi), r * math.sin(phi), z, theta])
    q = inverse(GEO, pose, arm)
    np.testing.assert_allclose(forward(GEO, q), pose, rtol=0, atol=TOL)
    if arm == "lefty":
        assert q[1] > 0
    else:
        assert q[1] < 0
    assert q[2] == pytest.approx(H2 - z, abs=1e-15)


@settings(max_examples=examples(100), deadline=None)
@given(r=RADIUS, phi=ANGLE)
def test_two_arm_configurations_are_mirror_images(r, phi):
    """lefty and righty reach the same point with J2 of opposite sign, mirrored about the
    line from J1 to the point: J1_l + J1_r = 2·atan2(y, x)."""
    pose = np.array([r * math.cos(phi), r * math.sin(phi), 0.1, 0.0])
    ql, qr = inverse(GEO, pose, "lefty"), inverse(GEO, pose, "righty")
    assert ql[1] == pytest.approx(-qr[1], abs=1e-9)
    assert wrap(ql[0] + qr[0] - 2 * phi) == pytest.approx(0, abs=1e-9)


@pytest.mark.parametrize("arm", ["lefty", "righty"])
def test_vectorised_equals_per_row(arm):
    rng = np.random.default_rng(3)
    n = 64
    sign = 1 if arm == "lefty" else -1
    q = np.stack(
        [
            rng.uniform(-3, 3, n),
            sign * rng.uniform(0.05, 3.0, n),
            rng.uniform(0, 0.2, n),
            rng.uniform(-6, 6, n),
        ],
        -1,
    )
    poses = forward(GEO, q)
    assert poses.shape == (n, 4)
    for i in range(n):
        np.testing.assert_array_equal(poses[i], forward(GEO, q[i]))
    back = inverse(GEO, poses, arm)
    assert back.shape == (n, 4)
    for i in range(n):
        np.testing.assert_array_equal(back[i], inverse(GEO, poses[i], arm))
    assert_same_joints(back, q)
    # higher-rank batches broadcast too
    cube = q.reshape(4, 16, 4)
    np.testing.assert_array_equal(forward(GEO, cube), poses.reshape(4, 16, 4))
    np.testing.assert_array_equal(
        inverse(GEO, poses.reshape(4, 16, 4), arm), back.reshape(4, 16, 4)
    )


def test_single_pose_shapes():
    assert forward(GEO, [0, 0, 0, 0]).shape == (4,)
    assert inverse(GEO, (0.2, 0.1, 0.0, 0.0)).shape == (4,)
    assert inverse(GEO, (0.2, 0.1, 0.0, 0.0)).dtype == float


def test_inverse_default_arm_is_lefty():
    pose = [0.2, 0.1, 0.0, 0.0]
    np.testing.assert_array_equal(inverse(GEO, pose), inverse(GEO, pose, "lefty"))


# --------------------------------------------------------------------------- unreachable


def _reach_by(err: UnreachableError) -> float:
    m = re.search(r"out of the arm's reach by (-?\d+\.\d+) m", str(err))
    assert m, str(err)
    return float(m.group(1))


@pytest.mark.parametrize("arm", ["lefty", "righty"])
@pytest.mark.parametrize(
    ("r", "by"),
    [
        (L1 + L2 + 0.05, 0.05),
        (L1 + L2 + 0.001, 0.001),
        (1.0, 1.0 - (L1 + L2)),
        (abs(L1 - L2) - 0.03, 0.03),
        (0.0, abs(L1 - L2)),
        (0.05, abs(L1 - L2) - 0.05),
    ],
)
def test_unreachable_pose(arm, r, by):
    phi = 0.7
    pose = [r * math.cos(phi), r * math.sin(phi), 0.05, 0.0]
    with pytest.raises(UnreachableError, match="out of the arm's reach by") as info:
        inverse(GEO, pose, arm)
    assert _reach_by(info.value) == pytest.approx(by, abs=1e-4)
    assert f"{r:.4f} m from J1" in str(info.value)
    assert "reach 0.1000..0.3500 m" in info.value.detail
    assert info.value.location == f"({pose[0]:.4f}, {pose[1]:.4f}) m"


def test_unreachable_in_a_batch_names_the_bad_row():
    poses = np.array([[0.2, 0.0, 0.0, 0.0], [0.0, 0.4, 0.0, 0.0], [0.3, 0.0, 0.0, 0.0]])
    with pytest.raises(UnreachableError, match="out of the arm's reach by") as info:
        inverse(GEO, poses)
    assert info.value.location == "(0.0000, 0.4000) m"
    assert _reach_by(info.value) == pytest.approx(0.05, abs=1e-4)


def test_boundary_poses_are_reachable():
    for r in (L1 + L2, abs(L1 - L2)):
        q = inverse(GEO, [r, 0, 0, 0])
        np.testing.assert_allclose(forward(GEO, q)[:2], [r, 0], atol=1e-7)


def test_bad_arm_rejected():
    with pytest.raises(ValueError, match="arm"):
        inverse(GEO, [0.2, 0.1, 0, 0], "both")


# --------------------------------------------------------------------------- acceleration


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tool_xy_acceleration_matches_finite_difference(seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(-2, 2, 4)
    b = rng.uniform(-1.5, 1.5, 4)
    w = rng.uniform(1, 6, 4)

    def q_of(t):
        t = np.asarray(t)[..., None]
        return a + b * np.sin(w * t)

    t = np.linspace(0, 2, 41)
    q = q_of(t)
    qd = b * w * np.cos(w * t[:, None])
    qdd = -b * w**2 * np.sin(w * t[:, None])
    ax, ay = tool_xy_acceleration(GEO, q, qd, qdd)
    assert ax.shape == ay.shape == t.shape

    h = 1e-4
    fd = (forward(GEO, q_of(t + h)) - 2 * forward(GEO, q_of(t)) + forward(GEO, q_of(t - h))) / h**2
    scale = np.max(np.hypot(fd[:, 0], fd[:, 1]))
    assert scale > 0.1  # a non-trivial trajectory
    np.testing.assert_allclose(ax, fd[:, 0], rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(ay, fd[:, 1], rtol=0, atol=1e-6 * scale)
    # one row at a time, and plain lists, give the same numbers
    ax0, ay0 = tool_xy_acceleration(GEO, list(q[5]), list(qd[5]), list(qdd[5]))
    assert ax0 == pytest.approx(ax[5], abs=1e-12) and ay0 == pytest.approx(ay[5], abs=1e-12)


def test_tool_xy_acceleration_hand_computed():
    # stretched along x, J1 spinning at w with no angular acceleration: centripetal −(l1+l2) w²
    ax, ay = tool_xy_acceleration(GEO, np.zeros(4), np.array([2.0, 0, 0, 0]), np.zeros(4))
    assert ax == pytest.approx(-(L1 + L2) * 4.0, abs=1e-12)
    assert ay == pytest.approx(0.0, abs=1e-12)
    # J1 accelerating from rest: tangential (l1+l2) α along +y
    ax, ay = tool_xy_acceleration(GEO, np.zeros(4), np.zeros(4), np.array([3.0, 0, 0, 0]))
    assert (ax, ay) == (pytest.approx(0.0, abs=1e-12), pytest.approx((L1 + L2) * 3.0))
    # J3 and J4 never move the tool horizontally
    ax, ay = tool_xy_acceleration(
        GEO, np.zeros(4), np.array([0, 0, 1.0, 5.0]), np.array([0, 0, 9.0, 7.0])
    )
    assert (ax, ay) == (0.0, 0.0)


# --------------------------------------------------------------------------- joint ranges


@pytest.fixture
def limits(robot):
    return robot.limits


def test_check_joint_ranges_inside(limits):
    require_joint_ranges(limits, np.array([0.0, 1.0, 0.1, 0.0]), "c5")
    require_joint_ranges(limits, limits.position_min.copy(), "c5")  # bounds are inside
    require_joint_ranges(limits, limits.position_max.copy(), "c5")


@pytest.mark.parametrize(("index", "name"), list(enumerate(["J1", "J2", "J3", "J4"])))
@pytest.mark.parametrize("side", ["below", "above"])
def test_check_joint_ranges_names_the_joint(limits, index, name, side):
    q = np.array([0.0, 1.0, 0.1, 0.0])
    q[index] = (
        limits.position_min[index] - 0.01 if side == "below" else limits.position_max[index] + 0.01
    )
    with pytest.raises(
        UnreachableError,
        match=rf"^location s1,3 is unreachable: {name} = -?\d+\.\d{{4}} is {side} "
        rf"its range by 0\.0100",
    ) as info:
        require_joint_ranges(limits, q, "s1,3")
    assert info.value.location == "s1,3"
    assert info.value.detail.startswith(name)


def test_check_joint_ranges_reports_first_joint(limits):
    q = np.array([10.0, 10.0, 10.0, 10.0])
    with pytest.raises(UnreachableError, match=r": J1 = 10\.0000 is above"):
        require_joint_ranges(limits, q, "c1")


def test_joint_margins(limits):
    q = np.array([[0.0, 0.0, 0.05, 0.0], [3.0, -3.0, 0.25, 0.0]])
    lo, hi = joint_margins(limits, q)
    assert lo.shape == hi.shape == (2, 4)
    np.testing.assert_allclose(lo[0], -limits.position_min + [0, 0, 0.05, 0])
    np.testing.assert_allclose(hi[0], limits.position_max - [0, 0, 0.05, 0])
    assert hi[1, 0] < 0 and lo[1, 1] < 0 and hi[1, 2] < 0
