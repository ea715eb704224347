"""Certificates in the product: certify a range box (shrinking it when needed), re-check leaves
with arb, and the ``certificate.json`` document.

Used by ``verification: {method: certificate}`` in ``max_range`` problems and by
``rss6opt certify RESULT.json``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..intervals.krawczyk_arb import ArbRechecker
from ..results import versions
from ..robot import Robot
from .certificate import METHOD, Certificate, RangeCertifier, grid_cells, largest_certified

__all__ = ["CertificateOptions", "certify_box", "choose_initial_h", "recheck_leaves",
           "save_leaves"]


@dataclass
class CertificateOptions:
    """Settings of a certificate run (see ``verification.certificate`` in the schema).

    ``initial_h`` half-width of the initial grid cells (rad), or ``"auto"``
    (:func:`choose_initial_h`); ``cpu_limit`` CPU seconds per
    certificate attempt; ``shrink_tolerance`` the bracket of the shrink factor when the box
    itself cannot be certified; ``recheck`` leaves re-checked with arb (all when negative),
    drawn with ``seed``; ``min_width`` the narrowest leaf (rad) before a box is given up.
    """

    initial_h: float | str = "auto"
    cpu_limit: float = 600.0
    shrink_tolerance: float = 0.002
    recheck: int = 200
    seed: int = 0
    min_width: float = 1e-3


# Candidate half-widths of the initial grid (rad), largest first; 0.2 suits the paper robot,
# 0.045 Reachy Mini (docs/CERTIFICATE.md, "Limits").
INITIAL_H_CANDIDATES = (0.2, 0.14, 0.1, 0.07, 0.05, 0.045, 0.04, 0.035, 0.03, 0.025, 0.02)


def choose_initial_h(certifier: RangeCertifier, lo, hi, probes: int = 64,
                     pass_rate: float = 0.6, seed: int = 0,
                     candidates=INITIAL_H_CANDIDATES) -> tuple[float, list[dict]]:
    """The largest candidate half-width (rad) at which the Krawczyk inclusion holds on at
    least ``pass_rate`` of ``probes`` random cells of the initial grid of ``[lo, hi]``.

    The leaf size is set by how nonlinear the robot's DK is in θ (a cell too large fails and
    is split, one too small multiplies the cells by ``(h/h')⁶``), so it is measured rather
    than fixed. Only the grid changes: every leaf is still proved by the same test, so the
    choice cannot weaken the certificate. The probes see the third-order retry that a full
    batch of failing leaves gets. Returns ``(h, probes)`` with each candidate's pass rate.
    """
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    rng = np.random.default_rng(seed)
    kraw = certifier.kraw
    old_min = kraw.third_order_min
    kraw.third_order_min = 1
    tried: list[dict] = []
    try:
        for h in candidates:
            c_lo, c_hi = grid_cells(lo, hi, h)
            idx = rng.choice(len(c_lo), min(probes, len(c_lo)), replace=False)
            guess, _ = certifier.track(0.5 * (c_lo[idx] + c_hi[idx]))
            rate = float(np.mean(kraw.check(c_lo[idx], c_hi[idx], guess).inclusion))
            tried.append({"initial_h": h, "cells": int(len(c_lo)), "probes": int(len(idx)),
                          "inclusion_pass_rate": rate})
            if rate >= pass_rate:
                return h, tried
    finally:
        kraw.third_order_min = old_min
    return candidates[-1], tried


def recheck_leaves(certifier: RangeCertifier, cert: Certificate, n: int, seed: int = 0
                   ) -> dict:
    """Re-check ``n`` random leaves (all if ``n < 0`` or ``n ≥`` leaves) with arb balls.

    A leaf agrees when arb also proves its inclusion and every margin lower bound is at least
    the requirement. Returns counts, the CPU time and the largest difference between the float
    and the arb lower bounds.
    """
    leaves = cert.leaves
    total = len(leaves)
    if n < 0 or n >= total:
        idx = np.arange(total)
    else:
        idx = np.sort(np.random.default_rng(seed).choice(total, n, replace=False))
    # always include the leaves containing θ = 0 and the ones with the smallest proved margins
    extra = np.r_[leaves.containing(np.zeros(6)), np.argmin(leaves.margin_lo, axis=0)]
    idx = np.unique(np.r_[idx, extra]).astype(int)
    rc = ArbRechecker(certifier.kraw, det_scale=(certifier.sigma, certifier.Lc3, 4))
    t0 = time.process_time()
    failed, gap = [], 0.0
    req = certifier.required
    for k in idx:
        out = rc.leaf(leaves.lo[k], leaves.hi[k], leaves.x[k], leaves.C[k], leaves.M[k],
                      leaves.u[k])
        m = np.r_[out["margin_lo"], out["det_margin_lo"]]
        if not (out["inclusion"] and np.all(m >= req)):
            failed.append({"leaf": int(k), "inclusion": out["inclusion"], "margins": m})
        gap = max(gap, float(np.max(np.abs(m - leaves.margin_lo[k]))))
    cpu = time.process_time() - t0
    return {"checked": int(len(idx)), "of": int(total), "agreed": int(len(idx) - len(failed)),
            "random_subset": bool(len(idx) < total), "seed": seed,
            "always_included": "the leaves containing theta = 0 and, per margin, the leaf "
                               "with the smallest proved bound",
            "cpu_s": cpu, "cpu_s_per_leaf": cpu / max(len(idx), 1),
            "max_bound_difference": gap, "failed": failed[:20],
            "method": "every leaf check redone in arb ball arithmetic (python-flint, 128 bits): "
                      "SX Functions through ArbFunction, matrix algebra on arb balls, "
                      "determinants by arb_mat"}


def where_leaves_go(cert: Certificate) -> dict:
    """Leaf counts by width, by distance from home and the splits by failing check."""
    L = cert.leaves
    if not len(L):
        return {}
    w = np.max(L.hi - L.lo, axis=1)
    widths, counts = np.unique(np.round(w, 6), return_counts=True)
    r = np.max(np.maximum(np.abs(L.lo), np.abs(L.hi)), axis=1) / np.max(np.abs(np.r_[cert.lo,
                                                                                    cert.hi]))
    bins = np.array([0, 0.5, 0.8, 0.9, 0.95, 0.99, 1.0 + 1e-12])
    hist = np.histogram(r, bins)[0]
    tight = np.argmin(L.margin_lo - cert.required, axis=1)
    names = [f"j1_chain{i + 1}" for i in range(6)] + ["det_j2"]
    return {
        "by_width": {f"{a:.6g}": int(b) for a, b in zip(widths, counts, strict=True)},
        "by_outer_radius_fraction": {f"{bins[i]:.2f}-{min(bins[i + 1], 1):.2f}": int(hist[i])
                                     for i in range(len(hist))},
        "tightest_margin": {names[k]: int(np.sum(tight == k)) for k in range(7)
                            if np.any(tight == k)},
        "splits_by_failing_check": cert.splits,
    }


def certify_box(robot: Robot, lo, hi, j1_margin: float, det_margin: float,
                options: CertificateOptions | None = None, progress: bool = False
                ) -> tuple[dict, Certificate | None, RangeCertifier]:
    """Certify ``[lo, hi]``; when it cannot be, the largest ``s·[lo, hi]`` (shrink bisection).

    Returns the ``certificate.json`` document, the best certificate and the certifier.
    """
    opt = options or CertificateOptions()
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    certifier = RangeCertifier(robot, j1_margin, det_margin)
    t_cpu, t_wall = time.process_time(), time.perf_counter()
    h_probes = None
    initial_h = opt.initial_h
    if initial_h == "auto":
        initial_h, h_probes = choose_initial_h(certifier, lo, hi, seed=opt.seed)
    out = largest_certified(certifier, lo, hi, tolerance=opt.shrink_tolerance,
                            initial_h=initial_h, cpu_limit=opt.cpu_limit,
                            min_width=opt.min_width, progress=progress)
    cert = out["certificate"]
    recheck = recheck_leaves(certifier, cert, opt.recheck, opt.seed) if cert else None
    doc = {
        "robot": robot.name,
        "robot_hash": robot.geometry.parameter_hash,
        "box_requested": {"theta_min": lo, "theta_max": hi},
        "certified_whole_box": bool(cert is not None and out["factor"] >= 1.0),
        "factor": out["factor"],
        "factor_bracket": out["bracket"],
        "box": ({"theta_min": cert.lo, "theta_max": cert.hi} if cert else None),
        "method": METHOD,
        "certificate": cert.as_dict() if cert else None,
        "where_the_leaves_go": where_leaves_go(cert) if cert else None,
        "recheck": recheck,
        "probes": out["probes"],
        "counterexample": out["counterexample"],
        "cpu_s": time.process_time() - t_cpu,
        "wall_s": time.perf_counter() - t_wall,
        "settings": vars(opt),
        "initial_h": {"used": initial_h, "chosen_from_probes": h_probes},
        "timing_note": "CPU time of this process (one thread); the machine was shared with "
                       "other jobs, so wall time is longer",
        "versions": versions(),
        "units": "rad, relative to theta0; margins dimensionless",
    }
    return doc, cert, certifier


def save_leaves(cert: Certificate, path: str | Path) -> Path:
    """The leaves (θ boxes, centre poses, tube radii, margin bounds, paths) as ``.npz``."""
    import io

    from ..results import _atomic_write_bytes

    buf = io.BytesIO()
    L = cert.leaves
    np.savez_compressed(buf, lo=L.lo, hi=L.hi, x=L.x, u=L.u, margin_lo=L.margin_lo,
                        cell=np.array([p[0] for p in L.path]),
                        path=np.array([p[1] for p in L.path]))
    return _atomic_write_bytes(Path(path), buf.getvalue())
