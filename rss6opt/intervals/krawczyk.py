"""Parametric Krawczyk test with an affine solution model, over batches of parameter boxes.

For a system ``F(x, θ) = 0`` (``x`` ∈ Rⁿ unknown, ``θ`` ∈ Rᵐ parameter) and a box
``Θ = θ̌ + T``, one leaf check proves, or fails to prove, that for every ``θ ∈ Θ`` the system has
exactly one zero ``x(θ)`` in the slice ``x̌ + M T + Δ``, ``Δ = [−u, u]``, ``T = θ − θ̌``, and
bounds margins ``m(x(θ), θ)`` from below over the leaf. ``x̌`` is a float solution at ``θ̌``,
``C₀ ≈ F_x(x̌, θ̌)⁻¹`` and ``M = −C₀ F_θ`` (the tangent of the solution); they may be any floats:
the proof holds for whatever values are used, good ones only make it succeed. With
``Φ(θ) = F(x̌ + M T, θ)`` and ``J(θ, δ) = F_x(x̌ + M T + δ, θ)``, in outward-rounded interval
arithmetic (the argument is in ``docs/CERTIFICATE.md``):

1. ``b ∋ −C(θ) Φ(θ)`` for all θ ∈ Θ, with the affine preconditioner
   ``C(θ) = C₀ + Σ_j C_j T_j``, ``C_j = −C₀ (∂J/∂θ_j) C₀``; ``C₀ Φ`` from the second-order Taylor
   form ``C₀ Φ(θ̌) + C₀ Φ'(θ̌) T + ½ Tᵀ [C₀ Φ''(Θ)] T`` (``Φ'(θ̌) ≈ 0`` since M is the tangent),
   the rest ``Σ_j T_j C_j Φ`` by magnitudes;
2. ``A ∋ I − C(θ) J(θ, δ)`` for θ ∈ Θ, ``δ ∈ Δ_U = [−u_U, u_U]``: J by a second-order Taylor
   form in θ and a mean-value term in δ, the point matrices C₀, C_j applied to the Taylor
   coefficients before any magnitude is taken, so that the first-order terms cancel
   (``C₀ J_j + C_j J̌ ≈ 0``) instead of adding up as ``|C|·rad J`` would;
3. **inclusion** ``b + A Δ ⊂ int Δ`` with ``0 < u ≤ u_U``: for each θ exactly one zero in
   ``x̌ + M T + Δ``, and ``ρ(|A|) < 1``, so ``F_x`` is nonsingular there;
4. **margins**: ``g(θ, δ) = m(x̌ + M T + δ, θ)``, ``G = ∂g/∂θ = m_x M + m_θ`` over the tube;
   around ``θ_f``, at the end of each coordinate where ``G_kj`` has one sign (monotone) and at
   the centre otherwise, ``m_k ≥ g_k(θ_f, 0) + [G_k](Θ − θ_f) − |m_x,k| u``.

``det F_x`` on the leaf's solutions is enclosed as ``det(C₀ J) / det(C₀)`` by interval
elimination.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .function import IntervalFunction
from .linalg import _div, idet, imatvec, isum_products, mag, nonneg_matvec_up, pmatmul, pmatvec
from .ops import add, div, down, mul, sub, up

__all__ = ["AffineKrawczyk", "LeafBatch"]


@dataclass
class LeafBatch:
    """Results of :meth:`AffineKrawczyk.check` for N leaves (arrays with leading axis N).

    ``lo, hi`` θ boxes; ``c`` their centres; ``x`` float solutions there; ``C``, ``M`` the
    preconditioner and tangent; ``u`` the radius of Δ;
    ``newton``, ``inclusion`` the check outcomes; ``margin_lo`` (N, q) margin lower bounds
    (−∞ where the inclusion failed); ``det_lo, det_hi`` an enclosure of ``det F_x`` on the
    solution; ``tube_lo, tube_hi`` a box containing ``x(θ)`` for every θ of the leaf;
    ``score_krawczyk`` (N, m) and ``score_margin`` (N, q, m): how much each θ direction
    contributes to the inclusion residual and to each margin's loss; ``theta_f`` (N, q, m)
    the points where each margin's mean-value form is centred (its monotone-worst corner or
    face); ``margin_rem`` (N, q) each margin's loss ``|m_x| u`` from the tube's width;
    ``third_order`` (N,) where b was also taken from the third-order form.
    """

    lo: np.ndarray
    hi: np.ndarray
    c: np.ndarray
    x: np.ndarray
    C: np.ndarray
    M: np.ndarray
    u: np.ndarray
    newton: np.ndarray
    inclusion: np.ndarray
    margin_lo: np.ndarray
    det_lo: np.ndarray
    det_hi: np.ndarray
    tube_lo: np.ndarray
    tube_hi: np.ndarray
    score_krawczyk: np.ndarray
    score_margin: np.ndarray
    theta_f: np.ndarray
    margin_rem: np.ndarray
    third_order: np.ndarray

    def slice_at(self, k: np.ndarray, theta: np.ndarray):
        """Enclosure ``(lo, hi)`` of ``x̌ + M (θ − θ̌) + Δ`` of leaves ``k`` at points ``theta``
        (P, m): the set in which leaf k's zero at θ is unique (θ must lie in the leaf)."""
        k = np.asarray(k)
        theta = np.atleast_2d(theta)
        return affine_model(self.x[k], self.M[k], *sub(theta, theta, self.c[k], self.c[k]),
                            self.u[k])


def affine_model(x, M, dlo, dhi, u=None):
    """Enclosure of ``x + M D (+ [−u, u])`` for interval ``D = [dlo, dhi]``."""
    lo, hi = add(x, x, *pmatvec(M, dlo, dhi))
    if u is not None:
        lo, hi = add(lo, hi, -u, u)
    return lo, hi


def tube_radius(bmag, Amag, floor):
    """Float guess of Δ's radius: 1.1 × the fixed point of ``u = |b| + |A| u`` plus a floor
    (ε-inflation, Rump); NaN where the linear solve is not possible."""
    n = bmag.shape[-1]
    eye = np.eye(n)[None]
    with np.errstate(all="ignore"):
        ok = np.all(np.isfinite(Amag), axis=(1, 2)) & np.all(np.isfinite(bmag), axis=1)
        sys_ = np.where(ok[:, None, None], eye - Amag, eye)
        u = np.linalg.solve(sys_, np.where(ok[:, None], bmag, 0.0)[..., None])[..., 0]
    return np.where(ok[:, None], 1.1 * u + floor, np.nan)


def inclusion_test(blo, bhi, Amag, u, uU) -> np.ndarray:
    """The Krawczyk inclusion ``b + A [−u, u] ⊂ (−u, u)`` with ``0 < u ≤ uU``, rounded outwards.

    ``A [−u, u] = [−|A| u, |A| u]`` exactly; ``|A| u`` is bounded above. Passing implies
    ``|A| u < u`` with ``u > 0``, hence ``ρ(|A|) < 1`` (Perron–Frobenius).
    """
    Au = nonneg_matvec_up(Amag, u)
    inside = (up(bhi + Au) < u) & (down(blo - Au) > -u) & (u <= uU) & (u > 0)
    return np.all(inside, axis=1)


def _unvec(lo, hi, n, k):
    """(N, n·k, L) rows in column-major vec order → (N, n, k·L) with [i, j·L + l]."""
    N = lo.shape[0]
    lo, hi = lo.reshape(N, n * k, -1), hi.reshape(N, n * k, -1)  # (N, r) when L = 1
    L = lo.shape[2]
    return (lo.reshape(N, k, n, L).transpose(0, 2, 1, 3).reshape(N, n, k * L),
            hi.reshape(N, k, n, L).transpose(0, 2, 1, 3).reshape(N, n, k * L))


def _sum_endpoint(alo, ahi, blo, bhi):
    """``Σ_j a_j b_j`` over the last axis with endpoint products (exact signs: a product of
    two nonnegative intervals stays nonnegative, which midpoint-radius would lose)."""
    plo, phi = mul(alo, ahi, blo, bhi)
    slo, shi = plo[..., 0], phi[..., 0]
    for k in range(1, plo.shape[-1]):
        slo, shi = add(slo, shi, plo[..., k], phi[..., k])
    return slo, shi


def _matcols_up(P, Q):
    """Upper bound of ``P Q`` for nonnegative matrices (N, n, k) and (N, k, l)."""
    return np.stack([nonneg_matvec_up(P, Q[:, :, j]) for j in range(Q.shape[2])], axis=2)


class AffineKrawczyk:
    """The leaf check of the module docstring for one system and its margins.

    Parameters
    ----------
    system
        SX Function ``(x, θ) -> F`` (n equations in n unknowns).
    margins
        SX Function ``(x, θ) -> m`` (q margins).
    kappa_U
        First guess of the δ range for J: ``u_U = kappa_U · |b|`` (retried wider when the
        computed Δ does not fit).
    parametric
        Use the affine preconditioner C(θ) (default; off gives the plain parametric Krawczyk
        with a constant preconditioner, for comparison).
    third_order
        ``"failed"`` (default): where the inclusion fails with the second-order form of b,
        retry with b also from the third-order form (:meth:`_b_third_order`), intersected with
        the first; ``"always"``: on every leaf; ``"off"``: second order only.
    third_order_min
        With ``"failed"``, only when at least this many leaves of the batch failed (the
        third-order Functions cost ~0.3 s per call whatever the batch size; a few leaves are
        cheaper to bisect).
    """

    def __init__(self, system: ca.Function, margins: ca.Function, kappa_U: float = 1.5,
                 parametric: bool = True, retries: int = 2, third_order: str = "failed",
                 third_order_min: int = 64):
        if third_order not in ("off", "failed", "always"):
            raise ValueError(f"third_order must be 'off', 'failed' or 'always', got "
                             f"{third_order!r}")
        n, m = system.numel_in(0), system.numel_in(1)
        self.n, self.m, self.q = n, m, margins.numel_out(0)
        self.kappa_U, self.parametric, self.third_order = kappa_U, parametric, third_order
        self.retries, self.third_order_min = retries, third_order_min
        x, th = ca.SX.sym("x", n), ca.SX.sym("theta", m)
        F, mm = system(x, th), margins(x, th)
        self.point = ca.Function("krawczyk_point", [x, th],
                                 [F, ca.jacobian(F, x), ca.jacobian(F, th)],
                                 ["x", "theta"], ["F", "F_x", "F_theta"])
        self.point_box = IntervalFunction(ca.Function(
            "krawczyk_point_box", [x, th], [F, ca.jacobian(F, x)], ["x", "theta"],
            ["F", "F_x"]))
        self.margin_values = IntervalFunction(ca.Function(
            "krawczyk_m", [x, th], [mm], ["x", "theta"], ["m"]))
        self.margin_partials = IntervalFunction(ca.Function(
            "krawczyk_m_partials", [x, th], [ca.jacobian(mm, x), ca.jacobian(mm, th)],
            ["x", "theta"], ["m_x", "m_theta"]))
        # along the affine model x = x_c + M T + δ, T = θ − θ_c
        xc, tc, d = ca.SX.sym("x_c", n), ca.SX.sym("theta_c", m), ca.SX.sym("delta", n)
        M = ca.SX.sym("M", n, m)
        Fm = system(xc + M @ (th - tc) + d, th)
        J = ca.jacobian(Fm, d)  # = F_x on the model
        dPhi = ca.jacobian(Fm, th)  # = F_x M + F_θ
        dJ = ca.jacobian(ca.vec(J), th)
        d2Phi = ca.jacobian(ca.vec(dPhi), th)
        ins, names = [xc, tc, M, th, d], ["x_c", "theta_c", "M", "theta", "delta"]

        def fn(name, outs, out_names):
            return IntervalFunction(ca.Function(name, ins, [ca.densify(o) for o in outs],
                                                names, out_names))

        # at the centre: Φ, J, Φ', ∂J/∂θ
        self.centre = fn("krawczyk_centre", [Fm, J, dPhi, dJ], ["F", "J", "dPhi", "dJ"])
        # over Θ (δ = 0): Φ'' and ∂²J/∂θ²; over Θ × [−δ', δ']: ∂J/∂δ
        self.taylor = fn("krawczyk_taylor", [d2Phi, ca.jacobian(ca.vec(dJ), th)],
                         ["d2Phi", "d2J"])
        self.jac_delta = fn("krawczyk_jac_delta", [ca.jacobian(ca.vec(J), d)], ["dJ_delta"])
        # third order of Φ: Φ'' at the centre, and ∂³Φ_i/∂θ_j∂θ_l∂θ_k over Θ for the triples
        # j ≤ l ≤ k only (the tensor is symmetric; the unused entries of the Jacobian are not
        # in the Function's graph); entries [t·n + i], t indexing self.triples
        self.triples = [(j, l, k) for j in range(m) for l in range(j, m) for k in range(l, m)]
        d3 = ca.jacobian(ca.vec(d2Phi), th)  # [i + n j + n m l, k]
        d3_tri = ca.vertcat(*[d3[i + n * j + n * m * l, k] for j, l, k in self.triples
                              for i in range(n)])
        self.hess_centre = fn("krawczyk_hess_centre", [d2Phi], ["d2Phi"])
        self.taylor3 = fn("krawczyk_taylor3", [d3_tri], ["d3Phi"])

    # ---------------------------------------------------------------- float part
    def newton(self, theta: np.ndarray, x0: np.ndarray, iters: int = 6, tol: float = 1e-10):
        """Float Newton on ``F(·, θ_k) = 0`` from ``x0`` (N, n); returns ``x, F_x, F_θ, ok``."""
        N, n = len(theta), self.n
        fn = self.point.map(N)

        def evaluate(x):
            F, Fx, Ft = fn(x.T, theta.T)
            return (np.array(F).T, np.array(Fx).reshape(n, N, n).transpose(1, 0, 2),
                    np.array(Ft).reshape(n, N, self.m).transpose(1, 0, 2))

        x = np.array(x0, float)
        for _ in range(iters):
            F, Fx, _ = evaluate(x)
            with np.errstate(all="ignore"):
                ok = np.all(np.isfinite(Fx), axis=(1, 2)) & np.all(np.isfinite(F), axis=1)
                ok &= np.abs(np.linalg.det(np.where(ok[:, None, None], Fx, 1.0))) > 0
                Fx_s = np.where(ok[:, None, None], Fx, np.eye(n))
                step = np.linalg.solve(Fx_s, np.where(ok[:, None], F, 0.0)[:, :, None])[..., 0]
            x = np.where(ok[:, None], x - step, np.nan)
            if np.all(np.abs(step[ok]) < tol):
                break
        F, Fx, Ft = evaluate(x)
        ok = np.all(np.abs(F) < 1e-8, axis=1) & np.all(np.isfinite(x), axis=1)
        return x, Fx, Ft, ok

    def point_check(self, theta: np.ndarray, x0: np.ndarray):
        """Krawczyk at points θ (N, m): ``(lo, hi, ok)`` with exactly one zero of F(·, θ) in
        the box ``[lo, hi]`` where ``ok`` (the classical test on ``X = x̌ + [−v, v]``:
        ``−C F(x̌) + (I − C F_x(X)) [−v, v] ⊂ (−v, v)``)."""
        theta = np.atleast_2d(theta)
        n = self.n
        x, Fx, _, ok = self.newton(theta, x0)
        with np.errstate(all="ignore"):
            good = ok & (np.abs(np.linalg.det(np.where(ok[:, None, None], Fx, np.eye(n)))) > 0)
        x = np.where(good[:, None], x, 0.0)
        C = np.linalg.inv(np.where(good[:, None, None], Fx, np.eye(n)))
        (Flo, Fhi), _ = self.point_box(x, theta)
        blo, bhi = pmatvec(-C, Flo, Fhi)
        v = 4 * mag(blo, bhi) + 1e-13 * (1 + np.abs(x))
        (_, _), (Jlo, Jhi) = self.point_box((down(x - v), up(x + v)), theta)
        Amag = mag(*sub(np.eye(n)[None], np.eye(n)[None], *pmatmul(C, Jlo, Jhi)))
        ok = inclusion_test(blo, bhi, Amag, v, v) & good
        return down(x - v), up(x + v), ok

    def _floats(self, lo, hi, x0, x_fixed):
        """Centre solutions and the float parameters of the proof: x̌, C₀, M."""
        n = self.n
        c = 0.5 * (lo + hi)
        if x_fixed is None:
            x, Fx, Ft, ok = self.newton(c, x0)
        else:
            x, Fx, Ft, _ = self.newton(c, np.asarray(x_fixed, float), iters=0)
            ok = np.all(np.isfinite(x), axis=1)
        with np.errstate(all="ignore"):
            good = ok & np.all(np.isfinite(Fx), axis=(1, 2)) & np.all(np.isfinite(Ft), (1, 2))
            good &= np.abs(np.linalg.det(np.where(good[:, None, None], Fx, np.eye(n)))) > 0
        x = np.where(good[:, None], x, 0.0)
        C = np.linalg.inv(np.where(good[:, None, None], Fx, np.eye(n)))
        M = -C @ np.where(good[:, None, None], Ft, 0.0)
        return c, x, C, M, ok, good

    # ---------------------------------------------------------------- the check
    def check(self, lo: np.ndarray, hi: np.ndarray, x0: np.ndarray,
              x_fixed: np.ndarray | None = None) -> LeafBatch:
        """Check N leaves ``[lo, hi]`` (N, m) from guesses ``x0`` (N, n) of the solution at
        the centres (``x_fixed``: use these centre solutions as they are, no Newton)."""
        lo, hi = np.atleast_2d(lo).astype(float), np.atleast_2d(hi).astype(float)
        N, n, m, q = len(lo), self.n, self.m, self.q
        c, x, C, M, ok_newton, good = self._floats(lo, hi, x0, x_fixed)
        idx, ii = np.arange(N), np.arange(m)
        Tlo, Thi = down(lo - c), up(hi - c)  # Θ − θ̌ ⊂ [Tlo, Thi]
        h = mag(Tlo, Thi)
        zero_d = np.zeros((N, n))
        (F0lo, F0hi), (J0lo, J0hi), (P0lo, P0hi), (dJ0lo, dJ0hi) = self.centre(
            x, c, M, c, zero_d)
        # (column outputs come back 2-D; keep matrices 3-D for n = 1 or m = 1 too)
        J0lo, J0hi = J0lo.reshape(N, n, n), J0hi.reshape(N, n, n)
        P0lo, P0hi = P0lo.reshape(N, n, m), P0hi.reshape(N, n, m)
        (H2lo, H2hi), (HJlo, HJhi) = self.taylor(x, c, M, (lo, hi), zero_d)
        H2lo, H2hi = _unvec(H2lo, H2hi, n, m)  # [i, j·m + l] = ∂²Φ_i/∂θ_j∂θ_l over Θ
        # T_j T_l over the box, T_j² ≥ 0 on the diagonal; flattened [j·m + l]
        Plo, Phi = mul(Tlo[:, :, None], Thi[:, :, None], Tlo[:, None, :], Thi[:, None, :])
        Plo[:, ii, ii] = 0.0
        Plo, Phi = Plo.reshape(N, 1, m * m), Phi.reshape(N, 1, m * m)
        # affine preconditioner C(θ) = C₀ + Σ_j C_j T_j, C_j = −C₀ (∂J/∂θ_j) C₀
        dJ0 = _unvec(dJ0lo, dJ0hi, n, n)  # (N, n, n·m): [i, k·m + j] = ∂J_ik/∂θ_j at θ̌
        dJmid = (0.5 * (dJ0[0] + dJ0[1])).reshape(N, n, n, m)
        Cj = (-np.einsum("nab,nbcj,ncd->njad", C, dJmid, C) if self.parametric
              else np.zeros((N, m, n, n)))  # (N, m, n, n)
        Cjf = Cj.reshape(N * m, n, n)
        Cj_mag = nonneg_matvec_up(np.abs(Cj).reshape(N, m, n * n).transpose(0, 2, 1), h)
        Cj_mag = Cj_mag.reshape(N, n, n)  # ≥ Σ_j |C_j| h_j

        def rep(a):
            return np.repeat(a, m, axis=0)

        # centred pieces of C₀ J(θ, δ'), J along the affine model
        HJlo, HJhi = _unvec(HJlo, HJhi, n, n * m)  # [i, (k + n·j)·m + l]
        HJlo, HJhi = (a.reshape(N, n, m, n, m).transpose(0, 1, 3, 2, 4).reshape(N, n, -1)
                      for a in (HJlo, HJhi))  # [i, (k·m + j)·m + l] = ∂²J_ik/∂θ_j∂θ_l
        CJ0 = pmatmul(C, J0lo, J0hi)
        CdJ0 = pmatmul(C, *dJ0)
        CHJ = pmatmul(C, HJlo, HJhi)
        e1lo = CdJ0[0].reshape(N, n, n, m)  # [i, k, j] = (C₀ J_j)_ik
        e1hi = CdJ0[1].reshape(N, n, n, m)
        Tl4, Th4 = Tlo[:, None, None, :], Thi[:, None, None, :]
        Pl4, Ph4 = Plo[:, :, None, :], Phi[:, :, None, :]
        h2lo = 0.5 * CHJ[0].reshape(N, n, n, m * m)
        h2hi = 0.5 * CHJ[1].reshape(N, n, n, m * m)
        dCJ_theta = add(*isum_products(e1lo, e1hi, Tl4, Th4),
                        *isum_products(h2lo, h2hi, Pl4, Ph4))  # C₀ (J(θ, 0) − J̌)
        q2 = isum_products(HJlo.reshape(N, n, n, m * m), HJhi.reshape(N, n, n, m * m), Pl4, Ph4)

        def delta_terms(k, rad):
            """C₀ ∂_δJ δ' (centred) and |∂_δJ δ'| for leaves k, δ' ∈ [−rad, rad]."""
            (dlo_, dhi_), = self.jac_delta(x[k], c[k], M[k], (lo[k], hi[k]), (-rad, rad))
            dlo_, dhi_ = _unvec(dlo_, dhi_, n, n)  # [i, k·n + p] = ∂J_ik/∂δ_p
            K_ = len(k)
            w = (-rad[:, None, None, :], rad[:, None, None, :])
            CDd = pmatmul(C[k], dlo_, dhi_)
            t4 = isum_products(CDd[0].reshape(K_, n, n, n), CDd[1].reshape(K_, n, n, n), *w)
            qd = isum_products(dlo_.reshape(K_, n, n, n), dhi_.reshape(K_, n, n, n), *w)
            return t4, mag(*qd)

        # 1. b ∋ −C(θ) Φ(θ), Φ(θ) ∈ F̌ + Φ'(θ̌) T + ½ Tᵀ Φ''(Θ) T (Taylor, Lagrange remainder)
        C2 = pmatmul(C, H2lo, H2hi)
        s2lo, s2hi = isum_products(*C2, Plo, Phi)
        s1 = imatvec(*pmatmul(C, P0lo, P0hi), Tlo, Thi)  # C₀ Φ'(θ̌) T
        nlo, nhi = add(*add(*pmatvec(C, F0lo, F0hi), *s1), 0.5 * s2lo, 0.5 * s2hi)
        f2 = isum_products(H2lo, H2hi, Plo, Phi)
        f1 = up(mag(F0lo, F0hi) + mag(*imatvec(P0lo, P0hi, Tlo, Thi)))  # |Φ̌| + |Φ'(θ̌) T|
        fmag = up(f1 + 0.5 * mag(*f2))
        ext = nonneg_matvec_up(Cj_mag, fmag)  # |Σ_j T_j C_j Φ| ≤ Σ_j h_j |C_j| |Φ|
        blo, bhi = down(-nhi - ext), up(-nlo + ext)
        bmag = mag(blo, bhi)
        # 2. A ∋ I − C(θ) J(θ, δ), δ ∈ Δ_U
        CjJ0 = pmatmul(Cjf, rep(J0lo), rep(J0hi))
        CjJl = pmatmul(Cjf, rep(dJ0[0]), rep(dJ0[1]))
        CjJl = [a.reshape(N, m, n, n, m).transpose(0, 2, 3, 1, 4) for a in CjJl]  # [i,k,j,l]
        E1 = add(e1lo, e1hi, *(a.reshape(N, m, n, n).transpose(0, 2, 3, 1) for a in CjJ0))
        E2 = add(h2lo.reshape(N, n, n, m, m), h2hi.reshape(N, n, n, m, m), *CjJl)
        PJ_theta = add(*add(*CJ0, *isum_products(*E1, Tl4, Th4)),
                       *isum_products(E2[0].reshape(N, n, n, m * m),
                                      E2[1].reshape(N, n, n, m * m), Pl4, Ph4))
        eye = np.eye(n)[None]
        floor = 1e-12 * (1.0 + np.abs(x))

        def attempt(k, uU):
            """A, u and the inclusion for leaves k with the δ range uU."""
            t4, qd = delta_terms(k, uU)
            rest = up(0.5 * mag(q2[0][k], q2[1][k]) + qd)
            r3 = _matcols_up(Cj_mag[k], rest)  # |Σ_j T_j C_j (J − J̌ − Σ_l J_l T_l)|
            PJlo_, PJhi_ = add(PJ_theta[0][k], PJ_theta[1][k], *t4)
            Alo_, Ahi_ = sub(eye, eye, down(PJlo_ - r3), up(PJhi_ + r3))
            Amag_ = mag(Alo_, Ahi_)
            u_ = tube_radius(bmag[k], Amag_, floor[k])
            inc = inclusion_test(blo[k], bhi[k], Amag_, u_, uU) & good[k]
            CJk = add(*add(CJ0[0][k], CJ0[1][k], dCJ_theta[0][k], dCJ_theta[1][k]), *t4)
            return Amag_, u_, inc, CJk

        # 3. Δ near the fixed point of u = |b| + |A| u (ε-inflation, Rump), inside Δ_U;
        #    where u came out wider than u_U, widen u_U and retry
        u_U = self.kappa_U * np.nan_to_num(bmag, nan=np.inf) + floor
        Amag, u, inclusion, (CJlo, CJhi) = attempt(idx, u_U)
        order3 = np.zeros(N, bool)

        def retry(rows):
            for _ in range(self.retries):
                k = rows[~inclusion[rows] & good[rows]
                         & np.all(np.isfinite(u[rows]) & (u[rows] > 0), 1)
                         & np.any(u[rows] > u_U[rows], 1)]
                if not len(k):
                    break
                uU = 1.25 * u[k]
                Amag[k], u[k], inclusion[k], CJk = attempt(k, uU)
                u_U[k] = uU
                CJlo[k], CJhi[k] = CJk

        retry(idx)
        k = {"off": idx[:0], "failed": np.flatnonzero(~inclusion & good),
             "always": idx}[self.third_order]
        if len(k) and (len(k) >= self.third_order_min or self.third_order == "always"):
            # b from the third-order form too: both enclose −C(θ)Φ(θ), so does the intersection
            b3lo, b3hi = self._b_third_order(k, x, c, M, C, lo, hi, Tlo, Thi, Plo, Phi,
                                             F0lo, F0hi, s1, ext, f1, Cj_mag)
            blo[k], bhi[k] = np.maximum(blo[k], b3lo), np.minimum(bhi[k], b3hi)
            bmag[k] = mag(blo[k], bhi[k])
            u_U[k] = self.kappa_U * np.nan_to_num(bmag[k], nan=np.inf) + floor[k]
            Amag[k], u[k], inclusion[k], CJk = attempt(k, u_U[k])
            CJlo[k], CJhi[k] = CJk
            retry(k)
            order3[k] = True
        # 4. margins on g(θ, δ) = m(x̌ + M T + δ, θ), G = m_x M + m_θ over the tube
        tube_lo, tube_hi = affine_model(x, M, Tlo, Thi, u)
        (mxlo, mxhi), (mtlo, mthi) = self.margin_partials((tube_lo, tube_hi), (lo, hi))
        mxlo, mxhi = mxlo.reshape(N, q, n), mxhi.reshape(N, q, n)
        mtlo, mthi = mtlo.reshape(N, q, m), mthi.reshape(N, q, m)
        Glo, Ghi = add(*_sum_endpoint(mxlo[:, :, None, :], mxhi[:, :, None, :],
                                      np.swapaxes(M, 1, 2)[:, None],
                                      np.swapaxes(M, 1, 2)[:, None]), mtlo, mthi)
        th_f = np.where(Glo >= 0, lo[:, None, :], np.where(Ghi <= 0, hi[:, None, :],
                                                           c[:, None, :]))
        dflo, dfhi = sub(th_f, th_f, c[:, None, :], c[:, None, :])
        rows = np.repeat(idx, q)
        xf = affine_model(x[rows], M[rows], dflo.reshape(N * q, m), dfhi.reshape(N * q, m))
        (mflo, _), = self.margin_values(xf, th_f.reshape(N * q, m))
        vlo = mflo.reshape(N, q, q)[:, np.arange(q), np.arange(q)]  # margin k at its θ_f
        Slo, Shi = sub(lo[:, None, :], hi[:, None, :], th_f, th_f)  # Θ − θ_f
        glo, _ = _sum_endpoint(Glo, Ghi, Slo, Shi)  # endpoint products keep G_kj S_j ≥ 0
        rem = nonneg_matvec_up(mag(mxlo, mxhi), u)
        margin_lo = down(add(vlo, vlo, glo, glo)[0] - rem)
        margin_lo = np.where(inclusion[:, None], margin_lo, -np.inf)
        # det F_x = det(C₀ J) / det(C₀)
        dlo, dhi = idet(CJlo, CJhi)
        clo, chi = idet(C, C, pivot=True)
        bad = (clo <= 0) & (chi >= 0)
        det_lo, det_hi = _div(dlo, dhi, clo, chi)
        det_lo, det_hi = np.where(bad, np.nan, det_lo), np.where(bad, np.nan, det_hi)
        # which θ directions matter
        curv = mag(*C2).reshape(N, n, m, m).sum(axis=3)
        score_k = np.max(curv * h[:, None, :] * h.sum(1)[:, None, None]
                         / np.maximum(bmag, 1e-300)[:, :, None], axis=1)
        score_m = mag(Glo, Ghi) * h[:, None, :] * (th_f == c[:, None, :])
        return LeafBatch(lo, hi, c, x, C, M, u, ok_newton, inclusion, margin_lo,
                         det_lo, det_hi, tube_lo, tube_hi, score_k, score_m, th_f, rem,
                         order3)

    def _b_third_order(self, k, x, c, M, C, lo, hi, Tlo, Thi, Plo, Phi, F0lo, F0hi, s1, ext,
                       f1, Cj_mag):
        """b ∋ −C(θ) Φ(θ) for leaves k from the third-order Taylor form with Lagrange
        remainder, ``Φ(θ) ∈ Φ(θ̌) + Φ'(θ̌) T + ½ Tᵀ Φ''(θ̌) T + ⅙ Σ_jlk Φ'''_jlk(Θ) T_j T_l T_k``.

        The point matrix C₀ multiplies every coefficient (``C₀ Φ''(θ̌)``, ``C₀ Φ'''(Θ)``)
        before any magnitude is taken; the symmetric third-order sum runs over triples
        j ≤ l ≤ k with weight the number of their distinct permutations (1, 3 or 6), with
        ``T_j T_l T_k`` enclosed as the product of ``T_j T_l`` (``Plo, Phi``, ``T_j² ≥ 0``) and
        ``T_k``; ``s1 ∋ C₀ Φ'(θ̌) T`` is that of the second-order form. The rest
        ``|Σ_j T_j C_j Φ(θ)| ≤ Σ_j h_j |C_j| |Φ(θ)|`` (``Cj_mag`` ≥ Σ_j h_j |C_j|) takes the
        smaller of ``ext`` (the second-order bound) and the same product with
        ``|Φ(θ)| ≤ f1 + ½ |Φ''(θ̌)[T, T]| + ⅙ |Φ'''(Θ)[T, T, T]|`` (``f1 ≥ |Φ(θ̌)| + |Φ'(θ̌) T|``).
        Returns ``(lo, hi)`` (K, n).
        """
        K, n, m = len(k), self.n, self.m
        zero_d = np.zeros((K, n))
        args = (x[k], c[k], M[k])
        (H2lo, H2hi), = self.hess_centre(*args, c[k], zero_d)
        C2 = pmatmul(C[k], *_unvec(H2lo, H2hi, n, m))  # C₀ Φ''(θ̌): [i, j·m + l]
        s2lo, s2hi = isum_products(*C2, Plo[k], Phi[k])
        (H3lo, H3hi), = self.taylor3(*args, (lo[k], hi[k]), zero_d)  # (K, triples·n)
        H3lo, H3hi = (a.reshape(K, -1, n).transpose(0, 2, 1) for a in (H3lo, H3hi))  # [i, t]
        C3 = pmatmul(C[k], H3lo, H3hi)
        tri = np.array(self.triples)
        w = np.array([float(len(set(itertools.permutations(t)))) for t in self.triples])
        Qlo, Qhi = mul(Plo[k, 0][:, tri[:, 0] * m + tri[:, 1]],
                       Phi[k, 0][:, tri[:, 0] * m + tri[:, 1]],
                       Tlo[k][:, tri[:, 2]], Thi[k][:, tri[:, 2]])
        Qlo, Qhi = mul(Qlo, Qhi, w, w)  # w_t T_j T_l T_k (outward: 3 and 6 are not exact)
        s3lo, s3hi = isum_products(*C3, Qlo[:, None, :], Qhi[:, None, :])
        s3lo, s3hi = div(s3lo, s3hi, 6.0, 6.0)
        nlo, nhi = add(*add(*pmatvec(C[k], F0lo[k], F0hi[k]), s1[0][k], s1[1][k]),
                       0.5 * s2lo, 0.5 * s2hi)
        nlo, nhi = add(nlo, nhi, s3lo, s3hi)
        # the same sums without C₀ bound |Φ(θ)| for the rest Σ_j T_j C_j Φ(θ)
        f2 = isum_products(*_unvec(H2lo, H2hi, n, m), Plo[k], Phi[k])
        f3 = div(*isum_products(H3lo, H3hi, Qlo[:, None, :], Qhi[:, None, :]), 6.0, 6.0)
        fmag = up(f1[k] + 0.5 * mag(*f2) + mag(*f3))
        e = np.minimum(ext[k], nonneg_matvec_up(Cj_mag[k], fmag))
        return down(-nhi - e), up(-nlo + e)
