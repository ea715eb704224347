"""Independent re-check of Krawczyk leaves with arb balls (python-flint).

For a stored leaf (its θ box, the float solution ``x̌`` at the centre, ``C₀``, ``M`` and the
tube radius ``u``) the checks of :mod:`.krawczyk` are redone in arb ball arithmetic: the SX
Functions through :class:`~.arb.ArbFunction`, the matrix algebra with numpy object arrays of
arb balls, the determinants with ``flint.arb_mat``. Nothing of the float path is reused but
the SX Functions and the leaf's float parameters (``C_j`` is recomputed from arb's midpoint of
``∂J/∂θ`` — any float matrices give a valid proof — and ``Δ_U = Δ``), so a rounding or
bookkeeping error in :mod:`.ops` / :mod:`.linalg` / :mod:`.krawczyk` shows up as a leaf that
fails here.
"""

from __future__ import annotations

import numpy as np
from flint import arb, arb_mat

from .arb import ArbFunction, ball, precision
from .krawczyk import AffineKrawczyk

__all__ = ["ArbRechecker"]


def _obj(values, rows, cols):
    """Column-major list of balls → object array (rows, cols)."""
    return np.array(values, dtype=object).reshape(cols, rows).T


def _pt(a):
    return np.vectorize(lambda v: arb(float(v)), otypes=[object])(np.asarray(a, float))


def _mag(a):
    """Upper bounds of |a| as exact arb points."""
    return np.vectorize(lambda v: arb(v.abs_upper()), otypes=[object])(a)


def float_down(a: arb) -> float:
    """A float ≤ every point of the ball ``a``."""
    lo = a.lower()
    f = float(lo)
    return f if arb(f) <= lo else float(np.nextafter(f, -np.inf))


def _lower_product(a, b):
    """Exact lower bound of the range of a·b from the ends (keeps signs, unlike balls)."""
    al, ah, bl, bh = a.lower(), a.upper(), b.lower(), b.upper()
    return min(al * bl, al * bh, ah * bl, ah * bh).lower()


def _sq(t):
    """T² for a ball T: [0, |T|²] when it contains 0."""
    if t.contains(0):
        return arb(0).union(arb(t.abs_upper()) ** 2)
    return t * t


def _imul(a: arb, b: arb) -> arb:
    """Product of the ranges of two balls from their end points (a ball ``m ± r`` times
    another loses ``2 r r'`` at the lower end of a positive product; the end points do not)."""
    p = [x * y for x in (a.lower(), a.upper()) for y in (b.lower(), b.upper())]
    return min(q.lower() for q in p).union(max(q.upper() for q in p))


def _det_no_pivot(A) -> arb:
    """det A by Gaussian elimination without pivoting (for matrices near the identity, where
    arb_mat's general determinant bound is much wider), products from end points."""
    a = [[A[i, j] for j in range(A.shape[1])] for i in range(A.shape[0])]
    n = len(a)
    det = arb(1)
    for k in range(n):
        p = a[k][k]
        det = _imul(det, p)
        for i in range(k + 1, n):
            f = a[i][k] / p
            for j in range(k + 1, n):
                a[i][j] = a[i][j] - _imul(f, a[k][j])
    return det


class ArbRechecker:
    """Re-checks leaves of an :class:`~.krawczyk.AffineKrawczyk` in arb.

    Parameters
    ----------
    kraw
        The float checker whose SX Functions are re-run.
    det_scale
        Optional ``(sigma, Lc3, pitch_index)``: also bound ``σ det F_x / (cos(pitch) L_c³)``.
    """

    def __init__(self, kraw: AffineKrawczyk, det_scale: tuple | None = None,
                 prec: int = 128):
        self.kraw, self.prec, self.det_scale = kraw, prec, det_scale
        self.centre = ArbFunction(kraw.centre.f, endpoint=True)
        self.taylor = ArbFunction(kraw.taylor.f, endpoint=True)
        self.jac_delta = ArbFunction(kraw.jac_delta.f, endpoint=True)
        self.third_order = kraw.third_order != "off"  # both forms, intersected
        if self.third_order:
            self.hess_centre = ArbFunction(kraw.hess_centre.f, endpoint=True)
            self.taylor3 = ArbFunction(kraw.taylor3.f, endpoint=True)
        self.partials = ArbFunction(kraw.margin_partials.f, endpoint=True)
        self.values = ArbFunction(kraw.margin_values.f, endpoint=True)

    def _b3(self, xs, cs, Mv, Th, T, P, Cp, F0, P0, ext, Cj_mag):
        """b from the third-order Taylor form (``AffineKrawczyk._b_third_order``): C₀ Φ(θ̌) +
        C₀ Φ'(θ̌) T + ½ Σ_jl C₀ Φ''_jl(θ̌) T_j T_l + ⅙ Σ_jlk C₀ Φ'''_jlk(Θ) T_j T_l T_k, the
        full sum over (j, l, k) here (no weights), and the rest ``± min(ext, Cj_mag |Φ|)``
        with ``|Φ|`` from the same third-order form without C₀."""
        n, m = self.kraw.n, self.kraw.m
        zero = [arb(0)] * n
        H2 = _obj(self.hess_centre(xs, cs, Mv, cs, zero)[0], n * m, m)  # [i + n j, l]
        H3 = self.taylor3(xs, cs, Mv, Th, zero)[0]  # [t n + i], t over the sorted triples
        tri = {jlk: t for t, jlk in enumerate(self.kraw.triples)}
        s = Cp @ F0 + (Cp @ P0) @ T
        s = s + sum(Cp @ H2[np.arange(n) + n * j, l] * P[j, l]
                    for j in range(m) for l in range(m)) / 2
        s3 = sum(Cp @ np.array([H3[n * tri[tuple(sorted((j, l, k)))] + i] for i in range(n)],
                               dtype=object) * (P[j, l] * T[k])
                 for j in range(m) for l in range(m) for k in range(m))
        s = s + s3 / 6
        f2 = sum(H2[np.arange(n) + n * j, l] * P[j, l] for j in range(m) for l in range(m))
        f3 = sum(np.array([H3[n * tri[tuple(sorted((j, l, k)))] + i] for i in range(n)],
                          dtype=object) * (P[j, l] * T[k])
                 for j in range(m) for l in range(m) for k in range(m)) / 6
        ext3 = Cj_mag @ (_mag(F0) + _mag(P0 @ T) + _mag(f2) / 2 + _mag(f3))
        e = [ext3[i] if ext3[i] < ext[i] else ext[i] for i in range(n)]
        return np.array([-(s[i]) + arb(0).union(e[i]).union(-e[i]) for i in range(n)],
                        dtype=object)

    def leaf(self, lo, hi, x, C, M, u) -> dict:
        """Re-check one leaf: ``inclusion`` (bool), ``margin_lo`` (q lower bounds, floats
        rounded down), ``det_margin_lo`` (when ``det_scale``)."""
        with precision(self.prec):
            return self._leaf(np.asarray(lo, float), np.asarray(hi, float),
                              np.asarray(x, float), np.asarray(C, float),
                              np.asarray(M, float), np.asarray(u, float))

    def _leaf(self, lo, hi, x, C, M, u):
        n, m, q = self.kraw.n, self.kraw.m, self.kraw.q
        c = 0.5 * (lo + hi)
        T = np.array([(arb(a) - arb(cc)).union(arb(b) - arb(cc))
                      for a, b, cc in zip(lo, hi, c, strict=True)], dtype=object)
        Th = [ball(a, b) for a, b in zip(lo, hi, strict=True)]
        Mv = [arb(float(v)) for v in M.T.ravel()]  # column-major
        xs, cs = [arb(float(v)) for v in x], [arb(float(v)) for v in c]
        zero = [arb(0)] * n
        F0, J0, P0, dJ0 = self.centre(xs, cs, Mv, cs, zero)
        F0 = np.array(F0, dtype=object)
        J0 = _obj(J0, n, n)
        P0 = _obj(P0, n, m)
        dJ0 = _obj(dJ0, n * n, m)  # [i + n k, j]
        H2, HJ = self.taylor(xs, cs, Mv, Th, zero)
        H2 = _obj(H2, n * m, m)  # [i + n j, l]
        HJ = _obj(HJ, n * n * m, m)  # [i + n k + n² j, l]
        uu = [arb(float(v)) for v in u]
        Dd = _obj(self.jac_delta(xs, cs, Mv, Th, [arb(0).union(v).union(-v) for v in uu])[0],
                  n * n, n)  # [i + n k, p]
        Cp, I = _pt(C), _pt(np.eye(n))
        h = np.array([max(abs(float(a - cc)), abs(float(b - cc))) for a, b, cc in
                      zip(lo, hi, c, strict=True)])
        # C_j from arb's midpoint of ∂J/∂θ_j
        dJmid = np.array([[float(dJ0[i + n * k, j].mid()) for j in range(m)]
                          for i in range(n) for k in range(n)]).reshape(n, n, m)
        Cj = -np.einsum("ab,bcj,cd->jad", C, dJmid, C)
        Cj_mag = sum(_pt(np.abs(Cj[j])) * arb(float(h[j])) for j in range(m))
        Cj_mag = _mag(Cj_mag)
        # T_j T_l with T_j² ≥ 0
        P = np.empty((m, m), dtype=object)
        for j in range(m):
            for l in range(m):
                P[j, l] = _sq(T[j]) if j == l else T[j] * T[l]
        # 1. b
        C2 = [[Cp @ H2[np.arange(n) + n * j, l] for l in range(m)] for j in range(m)]
        s2 = sum(C2[j][l] * P[j, l] for j in range(m) for l in range(m))
        n0 = Cp @ F0 + (Cp @ P0) @ T + s2 / 2
        f2 = sum(H2[np.arange(n) + n * j, l] * P[j, l] for j in range(m) for l in range(m))
        fmag = _mag(F0) + _mag(P0 @ T) + _mag(f2) / 2
        ext = Cj_mag @ fmag
        b = np.array([-(n0[i]) + arb(0).union(ext[i]).union(-ext[i]) for i in range(n)],
                     dtype=object)
        if self.third_order:
            b = np.array([b[i].intersection(b3[i]) for b3 in [self._b3(
                xs, cs, Mv, Th, T, P, Cp, F0, P0, ext, Cj_mag)] for i in range(n)],
                dtype=object)
        # 2. A = I − C(θ) J(θ, δ) over Θ × Δ
        dJ = np.empty((m, n, n), dtype=object)
        for j in range(m):
            dJ[j] = np.array([[dJ0[i + n * k, j] for k in range(n)] for i in range(n)],
                             dtype=object)
        HJm = np.empty((m, m, n, n), dtype=object)
        for j in range(m):
            for l in range(m):
                HJm[j, l] = np.array([[HJ[i + n * k + n * n * j, l] for k in range(n)]
                                      for i in range(n)], dtype=object)
        Dm = np.empty((n, n, n), dtype=object)
        for p in range(n):
            Dm[p] = np.array([[Dd[i + n * k, p] for k in range(n)] for i in range(n)],
                             dtype=object)
        delta = [arb(0).union(v).union(-v) for v in uu]
        CJ0 = Cp @ J0
        first = sum((Cp @ dJ[j] + _pt(Cj[j]) @ J0) * T[j] for j in range(m))
        second = sum((Cp @ HJm[j, l] / 2 + _pt(Cj[j]) @ dJ[l]) * P[j, l]
                     for j in range(m) for l in range(m))
        dterm = sum(Cp @ Dm[p] * delta[p] for p in range(n))
        rest = _mag(sum(HJm[j, l] * P[j, l] for j in range(m) for l in range(m))) / 2 + \
            _mag(sum(Dm[p] * delta[p] for p in range(n)))
        r3 = Cj_mag @ rest
        r3 = np.vectorize(lambda v: arb(0).union(v).union(-v), otypes=[object])(r3)
        A = I - (CJ0 + first + second + dterm + r3)
        K = b + A @ np.array(delta, dtype=object)
        inclusion = all((K[i] < uu[i]) and (K[i] > -uu[i]) for i in range(n))
        # 3. margins over the tube x̌ + M T + Δ
        tube = [arb(float(x[i])) + sum(arb(float(M[i, j])) * T[j] for j in range(m)) + delta[i]
                for i in range(n)]
        mx, mt = self.partials(tube, Th)
        mx, mt = _obj(mx, q, n), _obj(mt, q, m)
        Mp = _pt(M)
        G = np.array([[sum((_imul(mx[k, i], Mp[i, j]) for i in range(n)), arb(0)) + mt[k, j]
                       for j in range(m)] for k in range(q)], dtype=object)
        margin_lo = []
        for k in range(q):
            th_f = np.array([lo[j] if G[k, j] > 0 else hi[j] if G[k, j] < 0 else c[j]
                             for j in range(m)])
            dfa = [arb(float(th_f[j])) - arb(float(c[j])) for j in range(m)]
            xf = [arb(float(x[i])) + sum(arb(float(M[i, j])) * dfa[j] for j in range(m))
                  for i in range(n)]
            v = self.values(xf, [arb(float(t)) for t in th_f])[0][k]
            low = v.lower()
            for j in range(m):
                S = (arb(float(lo[j])) - arb(float(th_f[j]))).union(
                    arb(float(hi[j])) - arb(float(th_f[j])))
                low = low + _lower_product(G[k, j], S)
            low = low - sum(arb(mx[k, i].abs_upper()) * uu[i] for i in range(n))
            margin_lo.append(float_down(low))
        out = {"inclusion": bool(inclusion), "margin_lo": np.array(margin_lo)}
        if self.det_scale is not None:
            sigma, Lc3, ip = self.det_scale
            CJ = CJ0 + sum(Cp @ dJ[j] * T[j] for j in range(m)) + \
                sum(Cp @ HJm[j, l] / 2 * P[j, l] for j in range(m) for l in range(m)) + dterm
            dCJ = _det_no_pivot(CJ)  # near the identity: elimination in place is tight
            dC = arb_mat([[arb(float(v)) for v in row] for row in C]).det()
            det = dCJ / dC / tube[ip].cos() * sigma / arb(float(Lc3))
            out["det_margin_lo"] = float_down(det) if det.is_finite() else -np.inf
        return out
