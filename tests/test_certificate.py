"""The range certificate: each check in its path is broken on purpose and must be caught.

Independent references: exact solutions of toy systems, DK by continuation from home
(``dk_paths``, the sampled check) for the robot's margins, arb balls for the leaf re-check.
Boxes are small so that the whole file runs in seconds; the full certificate is a benchmark.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np
import pytest

from rss6opt.formulations.certificate import (
    Leaves,
    RangeCertifier,
    check_tiling,
    face_pairs,
    largest_certified,
)
from rss6opt.formulations.direct_kinematics import dk_paths
from rss6opt.intervals.krawczyk import AffineKrawczyk, inclusion_test
from rss6opt.intervals.krawczyk_arb import ArbRechecker

from .problems import paper_robot

R_SAMPLED = 0.9973837915301315  # results/max_range/result.json (sampled verification)
BINDING = np.array([1, 1, -1, -1, -1, 1.0])  # its binding corner (J1 of chains 1 and 6)


@functools.lru_cache(maxsize=1)
def certifier() -> RangeCertifier:
    return RangeCertifier(paper_robot())


@functools.lru_cache(maxsize=1)
def small_certificate():
    c = certifier().certify(np.full(6, -0.3), np.full(6, 0.3), initial_h=0.2)
    assert c.certified, c.reason
    return c


def reflect(pose):
    """The mirror assembly mode through the base plane z = 0 (all joints lie in z = 0)."""
    p = np.array(pose, float)
    return p * np.array([1, 1, -1, -1, -1, 1.0])


# ---------------------------------------------------------------- toy systems, exact answers
def _toy(expr_fn):
    x, t = ca.SX.sym("x", 1), ca.SX.sym("t", 1)
    return AffineKrawczyk(ca.Function("F", [x, t], [expr_fn(x, t)]),
                          ca.Function("m", [x, t], [x]))


def test_solution_lies_in_the_proved_tube_exactly():
    """x − θ² = 0: the affine model misses the solution by exactly (θ − θ̌)², and the bound is
    tight (u ≈ 1.1 h²), so weakening b or A by more than ~10 % lets the exact solution out."""
    K = _toy(lambda x, t: x - t**2)
    rng = np.random.default_rng(0)
    c = rng.uniform(-2, 2, 200)
    h = rng.uniform(0.01, 0.5, 200)
    L = K.check((c - h)[:, None], (c + h)[:, None], (c**2)[:, None])
    assert L.inclusion.all()
    for s in np.linspace(-1, 1, 9):
        th = c + s * h
        model = L.x[:, 0] + L.M[:, 0, 0] * (th - L.c[:, 0])
        assert np.all(np.abs(th**2 - model) <= L.u[:, 0])
    assert np.all(L.u[:, 0] <= 1.2 * h**2 + 1e-9)


def _toy2(expr_fn, **options):
    x, t = ca.SX.sym("x", 1), ca.SX.sym("t", 2)
    return AffineKrawczyk(ca.Function("F", [x, t], [expr_fn(x, t)]),
                          ca.Function("m", [x, t], [x]), **options)


def _cube_leaves(n=100, seed=0):
    """Leaves of x − (θ₁ + θ₂)³ = 0: centres, half-widths and exact solutions there."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(-1, 1, (n, 2))
    c[:4] = 0.0  # where the model is exactly flat and the remainder exactly (T₁ + T₂)³
    h = rng.uniform(0.01, 0.3, (n, 1)) * np.ones((1, 2))
    return c, h, np.sum(c, axis=1, keepdims=True) ** 3


def test_third_order_form_is_tight_and_contains_the_solution():
    """x − (θ₁ + θ₂)³ = 0 with C₀ = 1, C_j = 0: the affine model misses the solution by
    b = 3σ̌τ² + τ³ (σ̌ = θ̌₁ + θ̌₂, τ = T₁ + T₂). The third-order form encloses τ³ as
    ⅙·6·Σ_t w_t |T_j T_l T_k| = (2h)³ (triples j ≤ l ≤ k, weights 1, 3, 3, 1), exactly the
    deviation at the corner (h, h) of a leaf centred at 0, where the second-order form gives
    3× that. So dropping the cubic term, its weights or the ⅙, or Φ''(θ̌), lets the exact
    solution out; not using the third-order form leaves the tube 3× wider."""
    c, h, x0 = _cube_leaves()
    K = _toy2(lambda x, t: x - (t[0] + t[1]) ** 3, third_order="always")
    L = K.check(c - h, c + h, x0)
    assert L.inclusion.all() and L.third_order.all()
    for s1, s2 in [(1, 1), (-1, -1), (1, -1), (0.5, 1), (-1, 0.3), (0, 0)]:
        th = c + np.array([s1, s2]) * h
        model = L.x[:, 0] + np.einsum("nj,nj->n", L.M[:, 0], th - L.c)
        assert np.all(np.abs(np.sum(th, axis=1) ** 3 - model) <= L.u[:, 0])
    tau = 2 * h[:4, 0]
    assert np.all(L.u[:4, 0] <= 1.2 * tau**3 + 1e-9)  # tight: the third order was used
    off = _toy2(lambda x, t: x - (t[0] + t[1]) ** 3, third_order="off").check(
        c[:4] - h[:4], c[:4] + h[:4], x0[:4])
    assert np.all(off.u[:, 0] > 2.5 * tau**3)  # ... and the second order alone is 3× wider


def test_third_order_rest_of_the_affine_preconditioner():
    """x (1 + aθ) − θ³ = 0 on [−h, h], ah ≤ ½: C₀ = 1, M = 0, C₁ = −a, so −C(θ)Φ(θ) =
    T³ − aT⁴, whose rest aT⁴ is a third of b; its bound needs |Φ| ≤ |⅙ Φ'''| h³ = h³. The
    exact solution θ³/(1 + aθ) reaches h³/(1 − ah) = 2h³ at θ = −h; the tube is
    1.1 (h³ + ah⁴)/(1 − |A|), |A| ≈ (ah)², about 2.2 h³: without the cubic term in |Φ| the
    rest vanishes and the solution falls out."""
    a = 2.5
    x, t = ca.SX.sym("x", 1), ca.SX.sym("t", 1)
    K = AffineKrawczyk(ca.Function("F", [x, t], [x * (1 + a * t) - t**3]),
                       ca.Function("m", [x, t], [x]), third_order="always")
    h = np.array([0.2, 0.19, 0.15])
    L = K.check(-h[:, None], h[:, None], np.zeros((3, 1)))
    assert L.inclusion.all()
    for th in (-h, h, -0.9 * h):
        exact = th**3 / (1 + a * th)
        assert np.all(np.abs(exact - (L.x[:, 0] + L.M[:, 0, 0] * th)) <= L.u[:, 0])


def test_third_order_only_where_the_second_order_fails():
    """x + x²/2 = g(θ) = 0.3 sin³(3(θ₁ + θ₂)) + 0.1 θ₁: with ``"failed"`` the third-order
    form is tried exactly on the leaves whose inclusion fails at second order, proves some of
    them, and their tubes hold the exact solution ``x = √(1 + 2g) − 1``."""
    def f(x, t):
        return x + 0.5 * x**2 - 0.3 * ca.sin(3 * (t[0] + t[1])) ** 3 - 0.1 * t[0]

    def exact(th):
        return np.sqrt(1 + 2 * (0.3 * np.sin(3 * th.sum(1)) ** 3 + 0.1 * th[:, 0])) - 1

    rng = np.random.default_rng(1)
    c = rng.uniform(-1, 1, (200, 2))
    h = rng.uniform(0.02, 0.2, (200, 1)) * np.ones((1, 2))
    L = _toy2(f, third_order="failed", third_order_min=1).check(c - h, c + h, exact(c)[:, None])
    L2 = _toy2(f, third_order="off").check(c - h, c + h, exact(c)[:, None])
    assert np.array_equal(L.third_order, ~L2.inclusion)
    assert np.all(L.inclusion >= L2.inclusion) and np.sum(L.inclusion & ~L2.inclusion) >= 3
    ok = np.flatnonzero(L.inclusion)
    for s in [(1, 1), (-1, -1), (1, -1), (-0.7, 0.2)]:
        th = c[ok] + np.array(s) * h[ok]
        model = L.x[ok, 0] + np.einsum("nj,nj->n", L.M[ok, 0], th - L.c[ok])
        assert np.all(np.abs(exact(th) - model) <= L.u[ok, 0])
    few = slice(0, 60)  # fewer than third_order_min = 64 failures: left to bisection
    L = _toy2(f, third_order="failed").check(c[few] - h[few], c[few] + h[few],
                                             exact(c[few])[:, None])
    assert not L.third_order.any() and np.array_equal(L.inclusion, L2.inclusion[few])


def test_inclusion_fails_where_there_is_no_solution():
    """x² − θ = 0 has no real root for θ < 0: boxes reaching below 0 must never pass."""
    K = _toy(lambda x, t: x**2 - t)
    lo = np.array([[-0.01], [-0.2], [-1e-4], [0.1]])
    hi = np.array([[0.5], [0.3], [0.2], [0.9]])
    L = K.check(lo, hi, np.sqrt(np.maximum(0.5 * (lo + hi), 1e-6)))
    assert L.inclusion.tolist() == [False, False, False, True]


def test_inclusion_fails_across_a_fold():
    """x³ − x − θ: two roots merge at θ = 2/(3√3), x = 1/√3; a box across it must fail,
    boxes on the simple branch x > 1 pass."""
    K = _toy(lambda x, t: x**3 - x - t)
    fold = 2 / (3 * np.sqrt(3))
    lo = np.array([[fold - 0.05], [fold - 1e-3], [1.0]])
    hi = np.array([[fold + 0.05], [fold + 1e-3], [2.0]])
    guess = np.array([[1 / np.sqrt(3)], [1 / np.sqrt(3)], [1.4]])
    L = K.check(lo, hi, guess)
    assert L.inclusion.tolist() == [False, False, True]


def test_inclusion_test_is_the_krawczyk_condition():
    """b + A[−u, u] ⊂ (−u, u): the A Δ term, strictness, u > 0 and u ≤ u_U all matter."""
    A = np.array([[[0.5, 0.0], [0.0, 0.5]]])
    b = np.array([[0.1, 0.1]])
    u = np.array([[0.25, 0.25]])
    assert inclusion_test(-b, b, A, u, u)[0]
    assert not inclusion_test(-b, b, A, np.array([[0.19, 0.25]]), u)[0]  # only without A Δ
    assert not inclusion_test(-b, b, A, np.array([[0.2, 0.2]]), u)[0]  # boundary, not interior
    assert not inclusion_test(-b, b, A, u, 0.5 * u)[0]  # Δ outside Δ_U
    neg = -np.array([[0.25, 0.25]])
    assert not inclusion_test(-b, b, A, neg, u)[0]  # negative radius
    A2 = np.array([[[1.2, 0.0], [0.0, 0.1]]])
    assert not inclusion_test(0 * b, 0 * b, A2, u, u)[0]  # ρ(|A|) > 1, even with b = 0


def test_krawczyk_enclosures_contain_the_robot_solution():
    """Paper robot, random leaves: DK at every corner and random interior points lies in the
    proved tube, and every margin lower bound holds there (the mean-value forms are centred
    at corners for monotone margins, so the corners are where a dropped term shows)."""
    import itertools

    cert = certifier()
    rng = np.random.default_rng(1)
    n = 24
    c = rng.uniform(-0.7, 0.7, (n, 6))
    h = rng.uniform(0.05, 0.15, (n, 1))
    guess, _ = cert.track(c)
    L, mlo, ok = cert.check(c - h, c + h, guess)
    assert L.inclusion.all()
    corners = np.array(list(itertools.product([-1.0, 1.0], repeat=6)))
    units = np.vstack([corners, rng.uniform(-1, 1, (8, 6))])
    th = (c[:, None, :] + units[None] * h[:, None, :]).reshape(-1, 6)
    rows = np.repeat(np.arange(n), len(units))
    model = L.x[rows] + np.einsum("nij,nj->ni", L.M[rows], th - L.c[rows])
    pose, _, _, conv = cert.kraw.newton(th, model)
    assert conv.all()
    assert np.all(np.abs(pose - model) <= L.u[rows])
    assert np.all(cert.margins_at(pose, th) >= mlo[rows])
    # the Newton poses are the home branch: DK continuation from home on a subset
    sub = rng.choice(len(th), 40, replace=False)
    out = dk_paths(cert.robot, th[sub], cert.robot.home.pose)
    assert out["success"].all()
    np.testing.assert_allclose(out["pose"], pose[sub], atol=1e-7)


def test_point_leaves_are_tight():
    """On degenerate leaves (a point θ) every bound is within 1e-7 of the value at the DK
    solution: a wrong formula (e.g. det J2 without the cos(pitch) factor) shows up here."""
    cert = certifier()
    rng = np.random.default_rng(6)
    th = rng.uniform(-0.9, 0.9, (30, 6))
    guess, _ = cert.track(th)
    L, mlo, _ = cert.check(th, th, guess)
    assert L.inclusion.all()
    true = cert.margins_at(L.x, th)
    assert np.all(mlo <= true)
    np.testing.assert_allclose(mlo, true, rtol=1e-7, atol=1e-9)


def test_margin_test_rejects_a_box_below_the_required_margins():
    """The ±0.3 box has J1 margins down to about 0.31 and det margins about 2: requiring
    0.35 (or 3 for det J2) must fail although every leaf's Krawczyk test passes."""
    robot = paper_robot()
    for j1, det in ((0.35, 1e-3), (1e-3, 3.0)):
        c = RangeCertifier(robot, j1_margin=j1, det_margin=det).certify(
            np.full(6, -0.3), np.full(6, 0.3), initial_h=0.3, max_checks=64)
        assert not c.certified
        if j1 > 0.1:
            assert sum(c.splits[f"j1_chain{i}"] for i in range(1, 7)) > 0


# ---------------------------------------------------------------- margins and det J2
def test_det_identity():
    """det J2 = det F_p / cos(pitch) for F = (‖A − T‖² − l²)/(2l) (the certificate's det)."""
    robot = paper_robot()
    from rss6opt.formulations.max_range import margins_function

    p, t = ca.SX.sym("p", 6), ca.SX.sym("t", 6)
    F, _ = margins_function(robot)(p, t)
    f = ca.Function("d", [p, t], [ca.det(ca.jacobian(F, p)) / ca.cos(p[4])])
    rng = np.random.default_rng(4)
    for _ in range(10):
        pose = robot.home.pose + rng.normal(size=6) * [5, 5, 5, 0.2, 0.2, 0.2]
        th = rng.uniform(-1, 1, 6)
        assert float(f(pose, th)) == pytest.approx(robot.det_j2(pose, th, scaled=False),
                                                   rel=1e-10)


def test_margin_bounds_hold_near_the_binding_corner():
    """Leaves with a corner at the sampled binding corner: every proved lower bound (J1 and
    det J2) is below the margins at sampled points, and the J1 bound of chain 1 or 6 is close
    to the true minimum there (so a dropped remainder term would overshoot)."""
    cert = certifier()
    rng = np.random.default_rng(2)
    r = 0.95 * R_SAMPLED
    corner = r * BINDING
    h = np.array([0.01, 0.02, 0.04])[:, None] * np.ones(6)
    lo = np.minimum(corner, corner - 2 * h * BINDING)
    hi = np.maximum(corner, corner - 2 * h * BINDING)
    guess, _ = cert.track(0.5 * (lo + hi))
    L, mlo, _ = cert.check(lo, hi, guess)
    assert L.inclusion.all()
    pts = [corner[None].repeat(3, 0)] + [lo + rng.uniform(size=lo.shape) * (hi - lo)
                                         for _ in range(20)]
    true_min = np.full((3, 7), np.inf)
    for th in pts:
        out = dk_paths(cert.robot, th, cert.robot.home.pose)
        assert out["success"].all()
        true_min = np.minimum(true_min, cert.margins_at(out["pose"], th))
    assert np.all(mlo <= true_min)
    gap = np.min(true_min[:, [0, 5]] - mlo[:, [0, 5]], axis=1)
    assert gap[0] < 1e-3  # tight on the smallest leaf


def test_wider_box_is_never_certified_and_a_counterexample_is_reported():
    """0.02 rad beyond the sampled range: the box toward the binding corner cannot be certified,
    and the counterexample is confirmed by an independent DK continuation from home."""
    cert = certifier()
    s = R_SAMPLED + 0.02
    lo, hi = np.minimum(0, s * BINDING), np.maximum(0, s * BINDING)
    c = cert.certify(lo, hi, initial_h=0.3, cpu_limit=60)
    assert not c.certified
    ce = c.counterexample
    assert ce is not None
    assert np.all((lo - 1e-12 <= ce["theta"]) & (ce["theta"] <= hi + 1e-12))
    out = dk_paths(cert.robot, ce["theta"][None], cert.robot.home.pose)
    fails = (not out["success"][0]) or out["min_j1_margin"][0] < cert.required[0] \
        or out["min_det_margin"][0] < cert.required[6]
    assert fails


def test_largest_certified_bisects_the_shrink_factor():
    cert = certifier()
    s = R_SAMPLED + 0.02
    lo, hi = np.minimum(0, s * BINDING), np.maximum(0, s * BINDING)
    out = largest_certified(cert, lo, hi, tolerance=0.6, ladder=(0.99, 0.4), initial_h=0.3,
                            cpu_limit=30)
    assert out["certificate"] is not None and out["certificate"].certified
    assert out["factor"] == 0.4 and out["bracket"] == [0.4, 0.99]
    assert [p["certified"] for p in out["probes"]] == [False, False, True]
    assert not out["probes"][0]["certified"] and out["probes"][0]["factor"] == 1.0
    assert out["counterexample"] is not None


# ---------------------------------------------------------------- gluing, home, tiling
def test_small_box_certified_quickly():
    c = small_certificate()
    assert c.cpu_s < 30
    assert c.home["ok"] and c.face_pairs > 0
    assert check_tiling(c.lo, c.hi, 0.2, c.leaves)
    # proved bounds are below the margins DK from home finds at random points
    rng = np.random.default_rng(3)
    th = rng.uniform(-0.3, 0.3, (200, 6))
    out = dk_paths(certifier().robot, th, certifier().robot.home.pose)
    m = certifier().margins_at(out["pose"], th)
    assert np.all(m >= c.proved_margins)


def _replace_leaf(leaves: Leaves, k: int, x_new) -> Leaves:
    """Leaf k re-proved around another solution (it passes on its own)."""
    cert = certifier()
    L, mlo, ok = cert.check(leaves.lo[k:k + 1], leaves.hi[k:k + 1], None, x_fixed=x_new[None])
    assert L.inclusion[0]  # a valid proof, but of the mirrored assembly mode
    out = Leaves(*(getattr(leaves, f).copy() for f in ("lo", "hi", "x", "C", "M", "u",
                                                        "margin_lo")), list(leaves.path))
    out.x[k], out.C[k], out.M[k], out.u[k] = L.x[0], L.C[0], L.M[0], L.u[0]
    return out


def test_glue_catches_a_leaf_on_another_branch():
    c = small_certificate()
    cert = certifier()
    n_pairs, bad = cert.glue(c.leaves)
    assert len(bad) == 0
    k = 21  # an interior-ish leaf with neighbours on several sides
    mirror = _replace_leaf(c.leaves, k, reflect(c.leaves.x[k]))
    _, bad = cert.glue(mirror)
    pairs = face_pairs(c.leaves.lo, c.leaves.hi)
    involved = {tuple(p) for p in pairs if k in p}
    assert {tuple(p) for p in bad} == involved
    assert any(p[0] == k for p in involved) and any(p[1] == k for p in involved)


def test_home_check_catches_a_home_leaf_on_another_branch():
    c = small_certificate()
    cert = certifier()
    k = int(c.leaves.containing(np.zeros(6))[0])
    assert cert.home_check(c.leaves)["ok"]
    mirror = _replace_leaf(c.leaves, k, reflect(c.leaves.x[k]))
    assert not cert.home_check(mirror)["ok"]


def test_tiling_check_catches_gaps_and_overlaps():
    c = small_certificate()
    L = c.leaves
    assert check_tiling(c.lo, c.hi, 0.2, L)

    def sub(keep):
        return Leaves(L.lo[keep], L.hi[keep], L.x[keep], L.C[keep], L.M[keep], L.u[keep],
                      L.margin_lo[keep], [L.path[i] for i in keep])

    assert not check_tiling(c.lo, c.hi, 0.2, sub(np.arange(1, len(L))))  # a gap
    assert not check_tiling(c.lo, c.hi, 0.2, sub(np.r_[np.arange(len(L)), 0]))  # twice
    moved = sub(np.arange(len(L)))
    moved.hi[3, 2] += 1e-9
    assert not check_tiling(c.lo, c.hi, 0.2, moved)


# ---------------------------------------------------------------- arb re-check
def test_arb_recheck_agrees_and_catches_weakened_leaves():
    c = small_certificate()
    cert = certifier()
    rc = ArbRechecker(cert.kraw, det_scale=(cert.sigma, cert.Lc3, 4))
    L = c.leaves
    for k in range(0, len(L), 16):
        out = rc.leaf(L.lo[k], L.hi[k], L.x[k], L.C[k], L.M[k], L.u[k])
        assert out["inclusion"]
        assert np.all(out["margin_lo"] >= cert.required[:6])
        assert out["det_margin_lo"] >= cert.required[6]
        assert np.all(np.abs(out["margin_lo"] - L.margin_lo[k, :6]) < 0.05)
    k = 5
    # a tube claimed twice as thin fails the arb inclusion
    assert not rc.leaf(L.lo[k], L.hi[k], L.x[k], L.C[k], L.M[k], 0.5 * L.u[k])["inclusion"]
    # a leaf claimed twice as wide (same tube) fails, or its margins fall
    lo2 = L.lo[k] - (L.hi[k] - L.lo[k])
    out = rc.leaf(lo2, L.hi[k], L.x[k], L.C[k], L.M[k], L.u[k])
    assert not out["inclusion"]


def test_arb_recheck_uses_the_third_order_form_soundly():
    """The arb re-check of x − (θ₁ + θ₂)³ = 0 on [−h, h]²: the exact deviation of the affine
    model reaches (2h)³ at the corners, so a tube of 0.95·(2h)³ must fail in arb (a weakened
    arb third-order term would pass it), and one of 1.1·(2h)³ passes only with the third
    order (the second order alone needs 3× that)."""
    K = _toy2(lambda x, t: x - (t[0] + t[1]) ** 3, third_order="always")
    rc = ArbRechecker(K)
    h = 0.2
    lo, hi, x, C, M = np.full(2, -h), np.full(2, h), np.zeros(1), np.eye(1), np.zeros((1, 2))
    dev = (2 * h) ** 3
    assert rc.leaf(lo, hi, x, C, M, np.array([1.1 * dev]))["inclusion"]
    assert not rc.leaf(lo, hi, x, C, M, np.array([0.95 * dev]))["inclusion"]
    rc.third_order = False
    assert not rc.leaf(lo, hi, x, C, M, np.array([1.1 * dev]))["inclusion"]
    # the rest Σ_j T_j C_j Φ: x (1 + aθ) − θ³, the solution's deviation 2h³ at θ = −h
    a, h = 2.5, 0.2
    xs, ts = ca.SX.sym("x", 1), ca.SX.sym("t", 1)
    K = AffineKrawczyk(ca.Function("F", [xs, ts], [xs * (1 + a * ts) - ts**3]),
                       ca.Function("m", [xs, ts], [xs]), third_order="always")
    L = K.check(np.array([[-h]]), np.array([[h]]), np.zeros((1, 1)))
    rc = ArbRechecker(K)
    args = np.array([-h]), np.array([h]), L.x[0], L.C[0], L.M[0]
    assert L.inclusion[0] and rc.leaf(*args, L.u[0])["inclusion"]
    assert not rc.leaf(*args, np.array([0.95 * 2 * h**3]))["inclusion"]


# ---------------------------------------------------------------- CLI
def _small_result(tmp_path, r=0.3):
    import json

    from .problems import ROOT

    doc = json.loads((ROOT / "results" / "max_range" / "result.json").read_text())
    doc["theta_min"], doc["theta_max"] = [-r] * 6, [r] * 6
    path = tmp_path / "result.json"
    path.write_text(json.dumps(doc))
    return path


def test_cli_certify_writes_the_certificate(tmp_path):
    import json

    from rss6opt.cli import main

    path = _small_result(tmp_path)
    assert main(["certify", str(path), "-q", "--recheck", "4", "--initial-h", "0.3"]) == 0
    cdoc = json.loads((tmp_path / "certificate.json").read_text())
    assert cdoc["certified_whole_box"] and cdoc["factor"] == 1.0
    c = cdoc["certificate"]
    assert c["certified"] and c["leaves"] > 0 and c["face_pairs"] > 0
    assert c["margins_proved"]["j1"] >= 1e-3 and c["margins_proved"]["det_j2"] >= 1e-3
    assert cdoc["recheck"]["agreed"] == cdoc["recheck"]["checked"] >= 4
    assert "Krawczyk" in cdoc["method"]
    assert json.loads(path.read_text())["verified"] == "certified"
    assert (tmp_path / "leaves.npz").stat().st_size > 0
    assert (tmp_path / "certificate.png").stat().st_size > 5000


def test_cli_certify_bad_input(tmp_path, capsys):
    from .problems import input_error_line

    missing = tmp_path / "nothing.json"
    assert "could not read" in input_error_line(capsys, ["certify", str(missing)], missing)
    other = tmp_path / "other.json"
    other.write_text('{"kind": "workspace"}')
    assert "expected a max_range result.json" in input_error_line(
        capsys, ["certify", str(other)], other)
    path = _small_result(tmp_path)
    import json

    doc = json.loads(path.read_text())
    doc["theta_min"] = [0.1] * 6
    path.write_text(json.dumps(doc))
    assert "theta_min < 0 < theta_max" in input_error_line(capsys, ["certify", str(path)], path)


# ---------------------------------------------------------------- in the product
def _range_problem(tmp_path, **changes):
    import yaml

    from .problems import PROBLEMS

    data = yaml.safe_load((PROBLEMS / "max_range.yaml").read_text())
    data["robot"] = str(PROBLEMS / "robots" / "paper.yaml")
    data.update({"formulation": "bisection", "lower": -0.3, "upper": 0.3, "initial_range": 0.1,
                 "bisection": {"sobol": 16},
                 "verification": {"sobol": 200, "refine": False, "method": "certificate",
                                  "certificate": {"initial_h": 0.3, "recheck": 3}}})
    data.update(changes)
    f = tmp_path / "range.yaml"
    f.write_text(yaml.safe_dump(data))
    return f


def test_solve_with_certificate_verification(tmp_path):
    import json

    from rss6opt.cli import main

    f = _range_problem(tmp_path)
    assert main(["solve", str(f), "-o", str(tmp_path / "out"), "-q"]) == 0
    res = json.loads((tmp_path / "out" / "result.json").read_text())
    assert res["verified"] == "certified"
    assert res["theta_max"] == [0.3] * 6 and res["sampled_optimum"]["theta_max"] == [0.3] * 6
    cdoc = json.loads((tmp_path / "out" / "certificate.json").read_text())
    assert cdoc["certified_whole_box"] and cdoc["recheck"]["agreed"] == cdoc["recheck"]["checked"]
    assert (tmp_path / "out" / "certificate.png").exists()


def test_certificate_verification_needs_positive_margins(tmp_path, capsys):
    from .problems import input_error_line

    f = _range_problem(tmp_path, margins={"j1": 0.0, "det_j2": 1e-3})
    line = input_error_line(capsys, ["solve", str(f), "-q"], f)
    assert "positive" in line


def test_split_rule_does_not_slice_leaves():
    """A margin short because of the tube (|m_x| u), with one tiny non-monotone direction, is
    split along the curvature direction; and no side narrower than a quarter of the widest is
    split (without these the paper robot's box with initial_h = 0.25 refined to 1e-3 rad)."""
    from types import SimpleNamespace

    cert = certifier()
    lo = np.zeros((2, 6))
    hi = np.array([[0.4] * 6, [0.4, 0.05, 0.4, 0.4, 0.4, 0.4]])
    score_m = np.zeros((2, 6, 6))
    score_m[:, 0, 1] = 1e-6  # chain 1's only non-monotone direction, negligible
    score_k = np.array([[0, 0, 0, 5.0, 1.0, 0], [0, 9.0, 0, 0, 1.0, 0]])
    L = SimpleNamespace(lo=lo, hi=hi, inclusion=np.array([True, False]),
                        score_margin=score_m, score_krawczyk=score_k,
                        margin_rem=np.full((2, 6), 1e-3))
    mlo = np.full((2, 7), 1.0)
    mlo[0, 0] = 0.0  # leaf 0: J1 of chain 1 short
    dims, why = cert._split_dims(L, mlo, np.array([0, 1]))
    assert why == ["j1_chain1", "inclusion"]
    assert dims[0] == 3  # the curvature direction, not the negligible direction 1
    assert dims[1] != 1  # direction 1 is already 8x narrower than the widest


def test_initial_h_auto_measures_the_leaf_size_each_robot_needs():
    """``initial_h: auto`` probes the Krawczyk test on random cells of each candidate grid:
    the paper robot's 0.2 rad cells pass at once, Reachy Mini's DK is about four times as
    nonlinear and needs the 6⁶ grid of ~0.045 rad cells at 0.99 of its sampled range (the
    grid its documented certificate uses, docs/CERTIFICATE.md); and the probe leaves the
    batch setting of the third-order retry as it was."""
    import json

    from rss6opt.formulations.certificate import grid_cells
    from rss6opt.formulations.certificate_problem import choose_initial_h
    from rss6opt.robot import robot_from_dict

    from .problems import ROOT

    paper = RangeCertifier(paper_robot(), 1e-3, 1e-3)
    h, tried = choose_initial_h(paper, -0.99 * np.ones(6), 0.99 * np.ones(6))
    assert h == 0.2 and tried[0]["inclusion_pass_rate"] >= 0.6
    doc = json.loads((ROOT / "results" / "max_range_reachy_mini" / "result.json").read_text())
    reachy = RangeCertifier(robot_from_dict(doc["problem"]["robot"]), 1e-3, 1e-3)
    lo, hi = 0.99 * np.array(doc["theta_min"]), 0.99 * np.array(doc["theta_max"])
    before = reachy.kraw.third_order_min
    h, tried = choose_initial_h(reachy, lo, hi)
    assert reachy.kraw.third_order_min == before
    assert 0.04 <= h <= 0.05, tried
    assert all(t["inclusion_pass_rate"] < 0.6 for t in tried[:-1]), tried
    assert len(grid_cells(lo, hi, h)[0]) == 6**6
