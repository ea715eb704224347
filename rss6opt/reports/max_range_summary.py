"""``summary.md`` of a ``max_range`` solve: the answers a robot's owner asks, from the result.

Every figure comes from the result values (``result.json``); the README quotes these tables
verbatim for the shipped problems (a test checks that they match the committed files).
"""

from __future__ import annotations

import math

import numpy as np

from ..formulations.max_range.limits import POSE_CLASSES, THETA_CLASSES


def _vec(x, fmt: str = "{:+.4f}") -> str:
    return "[" + ", ".join(fmt.format(v) for v in x) + "]"


def _pose(p) -> str:
    p = np.asarray(p, float)
    return (f"x, y, z = {_vec(p[:3], '{:.2f}')} mm, roll, pitch, yaw = "
            f"{_vec(np.degrees(p[3:]), '{:.1f}')} deg")


def _label(cls: str) -> str:
    return cls.replace("_", " ").replace("no dk", "no DK")


def _pct(x) -> str:
    return "–" if x is None else f"{100 * x:.2f} %"


def range_table(v: dict) -> list[str]:
    """Markdown lines: the range per chain (rad and deg) against the motor limits."""
    lo, hi = np.asarray(v["theta_min"]), np.asarray(v["theta_max"])
    ml = v["motor_limits"]
    lim = np.asarray(ml["theta_limits"])
    lines = ["| chain | θmin (rad) | θmax (rad) | θmin (deg) | θmax (deg) | motor limits (rad) "
             "| share of the motor travel |",
             "|---|---|---|---|---|---|---|"]
    for i in range(6):
        lines.append(f"| {i + 1} | {lo[i]:+.4f} | {hi[i]:+.4f} | {math.degrees(lo[i]):+.2f} | "
                     f"{math.degrees(hi[i]):+.2f} | [{lim[i, 0]:+.4f}, {lim[i, 1]:+.4f}] | "
                     f"{_pct(ml['span_fraction'][i])} |")
    return lines


def binding_lines(v: dict) -> list[str]:
    """Markdown lines: the binding constraints, their θ and the home-branch pose there."""
    rows = v.get("binding_summary") or []
    if not rows:
        return []
    lines = ["| binding constraint | where (θ, rad) | corner of the box | home-branch pose there |",
             "|---|---|---|---|"]
    for b in rows:
        lines.append(f"| {b['constraint']} | {_vec(b['theta'])} | "
                     f"{'yes' if b['is_corner'] else 'no'} | {_pose(b['pose'])} |")
    return lines


def limits_lines(la: dict) -> list[str]:
    """Markdown lines of the limits analysis (crank-angle box and pose boxes)."""
    lines = []
    tb = la.get("theta_box")
    if tb:
        lines += ["Crank angles in the bounds box (the motor limits), reached from home along "
                  "straight segments:", "",
                  "| samples | " + " | ".join(_label(c) for c in THETA_CLASSES)
                  + " | inside the proper box |",
                  "|---" * (len(THETA_CLASSES) + 2) + "|",
                  f"| {tb['samples']} | " + " | ".join(_pct(tb["fractions"][c])
                                                       for c in THETA_CLASSES)
                  + f" | {_pct(tb.get('inside_proper_box'))} |", ""]
        ex = tb["examples"].get("parallel_singularity")
        if ex:
            lines += [f"A segment that meets a parallel singularity: towards θ = "
                      f"{_vec(ex['theta'])} rad it stops at {_pose(ex['pose_reached'])} "
                      f"(det J2 margin {ex['min_det_margin']:.2g}).", ""]
    pbs = la.get("pose_boxes") or []
    if pbs:
        lines += ["Poses around home (working-mode IK):", "",
                  "| pose box (half-widths) | samples | "
                  + " | ".join(_label(c) for c in POSE_CLASSES)
                  + " | in the proper box |",
                  "|---" * (len(POSE_CLASSES) + 3) + "|"]
        for pb in pbs:
            h = np.asarray(pb["half_widths"])
            lines.append(f"| {pb['label']} (±{_vec(h[:3], '{:g}')} mm, "
                         f"±{_vec(np.degrees(h[3:]), '{:g}')} deg) | {pb['samples']} | "
                         + " | ".join(_pct(pb["fractions"][c]) for c in POSE_CLASSES)
                         + f" | {_pct(pb.get('in_proper_box'))} |")
        lines.append("")
        for pb in pbs:
            ex = pb.get("singular_example")
            if ex:
                lines += [f"A singular configuration inside '{pb['label']}': {_pose(ex['pose'])}"
                          f" (offset from home {_vec(ex['offset_from_home'][:3], '{:+.2f}')} mm,"
                          f" {_vec(np.degrees(ex['offset_from_home'][3:]), '{:+.1f}')} deg); "
                          f"θ = {_vec(ex['theta'])} rad, within the motor limits: "
                          f"{'yes' if ex['within_motor_limits'] else 'no'}, sign(J1) of home "
                          f"kept: {'yes' if ex['working_mode_kept'] else 'no'}, smallest "
                          f"singular value of the scaled J2 "
                          f"{min(ex['j2_scaled_singular_values']):.1e}.", ""]
    return lines


def summary_markdown(result, name: str, robot: str) -> str:
    """The summary of one solve (status, range, binding constraint, limits analysis)."""
    v = result.values
    req = v["margins_required"]
    b = v["bounds"]
    lines = [f"# {name}: proper motion range of '{robot}'", "",
             f"{v['range'].replace('_', '-')} range by {v['formulation']}; margins J1 ≥ "
             f"{req['j1']:g}, det J2 ≥ {req['det_j2']:g} (tolerance {req['tolerance']:g}); "
             f"bounds: {b['source']}; min_side {b['min_side']:g} rad.", "",
             f"Status: **{result.status.value}**, verified: **{v['verified']}**: "
             f"{(v.get('verification') or {}).get('reason', result.reason)}.", ""]
    lines += range_table(v) + [""]
    bl = binding_lines(v)
    if bl:
        lines += bl + [""]
    ref = v.get("reference_comparison")
    if ref:
        d = np.asarray(ref["difference_theta_max"])
        lines += [f"Reference ({ref['source']}): θmax = {_vec(ref['theta_max'])} rad; found − "
                  f"reference = {_vec(d, '{:+.5f}')} rad.", ""]
    la = v.get("limits_analysis")
    if la:
        lines += ["## Limits analysis", ""] + limits_lines(la)
    return "\n".join(lines).rstrip() + "\n"
