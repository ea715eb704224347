"""Command line: ``python -m rss6opt COMMAND ...`` (validate, info, solve, compare, certify,
codegen, export, check, bench, schema).

Exit codes: 0 success, 1 a solve that failed (or a result that is not verified), 2 bad input.
No traceback unless ``--debug``.
"""

from __future__ import annotations

import argparse
import sys
import traceback
import warnings

import numpy as np

from .config import GeometryWarning, RobotConfig, load_file, schema_text
from .errors import CannotAssemble, InputError, Rss6optError, SolveError

EXIT_OK, EXIT_FAILED, EXIT_INPUT = 0, 1, 2


def _print_warning(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, GeometryWarning):
        print(f"warning: {message}", file=sys.stderr)
    else:  # pragma: no cover - library warnings keep their usual form
        print(f"warning: {category.__name__}: {message}", file=sys.stderr)


# ---------------------------------------------------------------------------- commands
def cmd_validate(args) -> int:
    failed = 0
    for path in args.files:
        try:
            obj = load_file(path)
        except InputError as exc:
            print(str(exc), file=sys.stderr)
            failed += 1
            continue
        what = "robot" if isinstance(obj, RobotConfig) else f"{obj.kind} problem"
        print(f"{path}: ok ({what})")
    return EXIT_INPUT if failed else EXIT_OK


def cmd_info(args) -> int:
    from .robot import Robot

    obj = load_file(args.file)
    cfg = obj if isinstance(obj, RobotConfig) else obj.robot
    robot = Robot.from_config(cfg)
    print(robot_info(robot, home=not args.no_home))
    return EXIT_OK


def robot_info(robot, home: bool = True) -> str:
    """A text table of the chains, lengths, axes, symmetry and home pose."""
    from .geometry import find_symmetries

    g = robot.geometry
    lines = [f"robot '{g.name}' (parameter hash {g.parameter_hash})"]
    if g.description:
        lines.append(g.description)
    head = (f"{'chain':>5} {'B_i (mm, world)':>26} {'axis w_i':>22} {'l_TB':>7} {'l_AT':>7} "
            f"{'A_i (mm, platform)':>26} {'theta0':>16}")
    lines += [head, "-" * len(head)]

    def v3(x, fmt="{:8.2f}"):
        return "(" + ", ".join(fmt.format(c) for c in x) + ")"

    for i in range(6):
        lines.append(
            f"{i + 1:>5} {v3(g.base_joints[i]):>26} {v3(g.axes[i], '{:6.3f}'):>22} "
            f"{g.crank_lengths[i]:7.2f} {g.rod_lengths[i]:7.2f} {v3(g.platform_joints[i]):>26} "
            f"{g.theta0[i]:+8.4f} ({np.degrees(g.theta0[i]):+6.1f} deg)"
        )
    lines.append(f"L_c (mean platform-joint radius): {g.characteristic_length:.3f} mm")
    limited = bool(np.any(g.theta_limits[:, 1] - g.theta_limits[:, 0] < 2 * np.pi - 1e-9))
    if limited:
        lines.append("motor limits (rad, relative to theta0): " + ", ".join(
            f"{i + 1}: [{lo:+.4f}, {hi:+.4f}]" for i, (lo, hi) in enumerate(g.theta_limits)))
    rng = robot.proper_range
    if rng is not None:
        lines.append(f"proper range (rad, relative to theta0; from {rng.source}): " + ", ".join(
            f"{i + 1}: [{lo:+.4f}, {hi:+.4f}]"
            for i, (lo, hi) in enumerate(zip(rng.theta_min, rng.theta_max, strict=True))))
    syms = find_symmetries(g)
    if syms:
        lines.append(f"symmetry: {len(syms)} operations besides the identity")
        lines += [f"  - {s.describe()}"
                  + ("" if not limited or s.keeps_limits(g) else "; not of the motor limits")
                  for s in syms]
    else:
        lines.append("symmetry: none found (no rotation about z or vertical mirror maps the "
                     "chains onto each other)")
    if home:
        try:
            h = robot.home
            signs = "[" + ", ".join("+" if s > 0 else "-" for s in h.working_mode) + "]"
            lines.append(
                "home pose (theta = 0): [" + ", ".join(f"{x:.6g}" for x in h.pose) + "]"
            )
            lines.append(
                f"  sign(J1) = {signs}, sign(det J2) = {'+' if h.assembly_mode > 0 else '-'}, "
                f"det J2 scaled = {h.det_j2_scaled:.4g}, {h.iterations} Newton iterations"
            )
        except (SolveError, CannotAssemble) as exc:
            lines.append(f"home pose: not found ({exc})")
    return "\n".join(lines)


def cmd_solve(args, comparison: bool = False) -> int:
    from .config import load_problem
    from .pipeline import run

    problem = load_problem(args.file)
    if getattr(args, "scheduler", None):
        if problem.kind != "sweep":
            raise InputError(f"{args.file}: --scheduler: only sweep problems run on a Dask "
                             f"cluster; this file is kind {problem.kind}")
        problem.cluster.scheduler = args.scheduler
        problem.cluster.executor = "dask"
    progress = sys.stderr.isatty() and not args.quiet
    result, files = run(problem, args.output, progress=progress, comparison=comparison)
    if not args.quiet:
        for f in files:
            print(f"wrote {f}")
    line = f"{args.file}: {result.status.value}: {result.reason}"
    if result.success:
        print(line)
        return EXIT_OK
    print(line, file=sys.stderr)
    return EXIT_FAILED


def cmd_certify(args) -> int:
    """Prove a max_range result's box with interval arithmetic (docs/CERTIFICATE.md)."""
    import json
    from pathlib import Path

    from .formulations.certificate_problem import CertificateOptions, certify_box, save_leaves
    from .reports.max_range import write_certificate
    from .results import write_json_atomic
    from .robot import robot_from_dict

    path = Path(args.file)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: expected a max_range result.json, could not read it "
                         f"({type(exc).__name__}: {exc})") from None
    if not isinstance(doc, dict) or doc.get("kind") != "max_range" or "theta_min" not in doc:
        kind = doc.get("kind") if isinstance(doc, dict) else type(doc).__name__
        raise InputError(f"{path}: expected a max_range result.json with theta_min/theta_max "
                         f"(from 'rss6opt solve'), got kind {kind!r}")
    try:
        robot = robot_from_dict(doc["problem"]["robot"])
        lo, hi = np.array(doc["theta_min"], float), np.array(doc["theta_max"], float)
        j1, det = float(doc["margins_required"]["j1"]), float(doc["margins_required"]["det_j2"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: problem.robot, theta_min/theta_max or margins_required "
                         f"missing or malformed ({exc})") from None
    if lo.shape != (6,) or hi.shape != (6,) or not np.all((lo <= 0) & (0 <= hi) & (lo < hi)):
        raise InputError(f"{path}: theta_min/theta_max: expected six values each with "
                         f"theta_min < 0 < theta_max, got {lo.tolist()}, {hi.tolist()}")
    if not (j1 > 0 and det > 0):
        raise InputError(f"{path}: margins_required: the certificate needs positive j1 and "
                         f"det_j2 margins, got {j1:g}, {det:g}")
    options = CertificateOptions(initial_h=args.initial_h, cpu_limit=args.cpu_limit,
                                 shrink_tolerance=args.shrink_tolerance, recheck=args.recheck,
                                 seed=args.seed)
    out_dir = Path(args.output) if args.output else path.parent
    progress = sys.stderr.isatty() and not args.quiet
    cdoc, cert, _ = certify_box(robot, lo, hi, j1, det, options, progress)
    cdoc["result_file"] = str(path)
    files = write_certificate(cdoc, out_dir, doc.get("name") or robot.name)
    if cert is not None:
        files.append(save_leaves(cert, out_dir / "leaves.npz"))
        whole = cdoc["certified_whole_box"]
        doc["verified"] = "certified" if whole else doc.get("verified")
        doc["certified_range"] = {"factor": cdoc["factor"], "theta_min": cert.lo,
                                  "theta_max": cert.hi, "file": "certificate.json"}
        if out_dir == path.parent:
            files.append(write_json_atomic(path, doc))
    if not args.quiet:
        for f in files:
            print(f"wrote {f}")
    if cert is not None and cdoc["certified_whole_box"]:
        print(f"{path}: certified: {cert.reason}")
        return EXIT_OK
    if cert is not None:
        print(f"{path}: not certified as given; the largest certified box is "
              f"{cdoc['factor']:.4f} x the box (bracket {cdoc['factor_bracket']}): "
              f"{cert.reason}", file=sys.stderr)
    else:
        print(f"{path}: not certified: {cdoc['probes'][-1]['reason']}", file=sys.stderr)
    return EXIT_FAILED


def _initial_h(text: str) -> float | str:
    """``--initial-h``: ``auto`` or a half-width in (0, 1] rad."""
    if text == "auto":
        return text
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value <= 1:
        raise argparse.ArgumentTypeError(f"expected auto or a half-width in (0, 1] rad, "
                                         f"got {text!r}")
    return value


def _robot_from_file(path, range_file=None):
    """The :class:`~rss6opt.robot.Robot` of a robot file or of a problem file's ``robot:``,
    with the proper range of the max_range result ``range_file`` attached when given."""
    from .robot import Robot

    obj = load_file(path)
    robot = Robot.from_config(obj if isinstance(obj, RobotConfig) else obj.robot)
    if range_file:
        robot.attach_range(range_file)
    return robot


def cmd_codegen(args) -> int:
    from .codegen import export

    robot = _robot_from_file(args.file, args.range)
    res = export(robot, args.output, compile=args.compile)
    for f in res.files():
        print(f"wrote {f}")
    if res.library:
        print(f"{res.library.name}: compiled and loads with casadi.external")
    return EXIT_OK


def _numbers(values, option: str, file) -> list[float] | None:
    """Six numbers from the command line, or a one-line :class:`InputError` naming them."""
    if values is None:
        return None
    try:
        out = [float(v) for v in values]
    except ValueError:
        out = []
    if len(out) != 6 or not all(np.isfinite(out)):
        what = ("x y z (mm) roll pitch yaw (rad)" if option == "--pose"
                else "six crank angles (rad, relative to theta0)")
        raise InputError(f"{file}: {option}: expected {what}, got {' '.join(values)}")
    return out


def cmd_export(args) -> int:
    from .export import export

    robot = _robot_from_file(args.file)
    pose = _numbers(args.pose, "--pose", args.file)
    theta = _numbers(args.theta, "--theta", args.file)
    res = export(robot, args.output, args.format, pose=pose, theta=theta, source=str(args.file))
    for f in res.files:
        print(f"wrote {f}")
    return EXIT_OK


def cmd_check(args) -> int:
    from pathlib import Path

    from .reports.check import read_trajectory, run_check

    robot = _robot_from_file(args.robot, args.range)
    read_trajectory(args.trajectory, args.kind)  # bad input: exit 2 before any work
    out = args.output or Path("results") / "check" / Path(args.trajectory).stem
    result, files = run_check(robot, args.trajectory, out, args.kind)
    if not args.quiet:
        for f in files:
            print(f"wrote {f}")
    n = len(result.samples)
    if result.clean:
        print(f"{args.trajectory}: ok: {n} samples and every segment between them within the "
              "limits")
        return EXIT_OK
    v = result.first_violation
    when = f"t = {v['time']:g} s, " if v["time"] is not None else ""
    where = (f"at sample {v['sample']}" if v["where"] != "segment" else
             f"between samples {v['sample']} and {v['sample'] + 1} (s = {v['s']:.4f})")
    chains = f", chain(s) {v['chains']}" if v["chains"] else ""
    reason = v["reason"].split(": ", 1)[1] if v["where"] == "sample" else v["reason"]
    print(f"{args.trajectory}: first violation {where} ({when}{v['status']}{chains}): "
          f"{reason} ({len(result.violations)} violation(s) in all)", file=sys.stderr)
    return EXIT_FAILED


def cmd_bench(args) -> int:
    from .bench import run_benchmarks

    files = run_benchmarks(quick=args.quick, out_dir=args.output,
                           log=lambda m: print(m, file=sys.stderr))
    for f in files:
        print(f"wrote {f}")
    return EXIT_OK


def cmd_schema(args) -> int:
    text = schema_text()
    if args.output:
        from .results import write_text_atomic

        write_text_atomic(args.output, text)
        print(f"wrote {args.output}")
    else:
        sys.stdout.write(text)
    return EXIT_OK


# ---------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rss6opt",
        description="Kinematics, workspace and proper actuator motion range of 6-RSS robots.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("validate", help="check robot or problem files (exit 2 on errors)")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("info", help="print a robot's chains, symmetry and home pose")
    p.add_argument("file", metavar="FILE", help="robot file or problem file")
    p.add_argument("--no-home", action="store_true", help="skip the home-pose computation")
    p.set_defaults(func=cmd_info)

    for name, comparison, text in (
        ("solve", False, "solve a problem file and write its results"),
        ("compare", True, "run every formulation of a problem side by side"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument("file", metavar="FILE")
        p.add_argument("-o", "--output", metavar="DIR", help="output directory "
                       "(default: the file's output_dir, else results/<name>)")
        p.add_argument("-q", "--quiet", action="store_true", help="no progress, no file list")
        if name == "solve":
            p.add_argument("--scheduler", metavar="ADDRESS",
                           help="sweeps: run the points on this Dask scheduler "
                           "(tcp://host:8786) instead of a LocalCluster")
        p.set_defaults(func=lambda a, c=comparison: cmd_solve(a, comparison=c))

    p = sub.add_parser("certify", help="prove a max_range result's box with interval "
                       "arithmetic; writes certificate.json (exit 1 when not certified)")
    p.add_argument("file", metavar="RESULT", help="result.json of a max_range solve")
    p.add_argument("-o", "--output", metavar="DIR",
                   help="output directory (default: the result's folder, whose result.json "
                   "then records the certificate)")
    p.add_argument("--cpu-limit", type=float, default=600.0, metavar="S",
                   help="CPU seconds per certificate attempt (default 600)")
    p.add_argument("--initial-h", type=_initial_h, default="auto", metavar="RAD|auto",
                   help="half-width of the initial grid cells (rad), or auto (default): the "
                   "largest candidate at which most probe cells pass")
    p.add_argument("--shrink-tolerance", type=float, default=0.002, metavar="T",
                   help="bracket of the shrink factor when the box itself fails (default "
                   "0.002)")
    p.add_argument("--recheck", type=int, default=200, metavar="N",
                   help="leaves re-checked with arb balls, -1 for all (default 200)")
    p.add_argument("--seed", type=int, default=0, help="of the re-checked subset")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress, no file list")
    p.set_defaults(func=cmd_certify)

    p = sub.add_parser("codegen", help="write C code of a robot's kinematics (and compile it)")
    p.add_argument("file", metavar="FILE", help="robot file or problem file")
    p.add_argument("-o", "--output", metavar="DIR", required=True, help="output directory")
    p.add_argument("--compile", action="store_true",
                   help="build the shared library with gcc -O3 and check that it loads")
    p.add_argument("--range", metavar="RESULT", help="a max_range result.json: compile its "
                   "proper range into the header's default limits")
    p.set_defaults(func=cmd_codegen)

    p = sub.add_parser("export", help="write a MuJoCo (MJCF) or URDF model of a robot")
    p.add_argument("file", metavar="FILE", help="robot file or problem file")
    p.add_argument("--format", required=True, choices=("mjcf", "urdf"),
                   help="mjcf: <name>.xml; urdf: <name>.urdf and joint_states.yaml")
    p.add_argument("-o", "--output", metavar="DIR", required=True, help="output directory")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--pose", nargs=6, metavar="P", help="configuration of joint_states.yaml "
                       "(urdf) or of the keyframe 'given' (mjcf): x y z (mm) roll pitch yaw "
                       "(rad); default home")
    where.add_argument("--theta", nargs=6, metavar="T", help="the same from six crank angles "
                       "(rad, relative to theta0); the pose by DK on the home branch")
    p.set_defaults(func=cmd_export)
    p = sub.add_parser("check", help="check a trajectory of poses or crank angles against "
                       "the limits (exit 1 on a violation)")
    p.add_argument("trajectory", metavar="TRAJECTORY",
                   help="CSV (header x,y,z,roll,pitch,yaw or theta1..theta6, optional t) or .npy")
    p.add_argument("--robot", required=True, metavar="FILE", help="robot file or problem file")
    p.add_argument("--range", metavar="RESULT", help="a max_range result.json: check the "
                   "proper range too")
    p.add_argument("--kind", choices=("pose", "theta"), help="what the samples are (needed for "
                   ".npy; a CSV header says it)")
    p.add_argument("-o", "--output", metavar="DIR",
                   help="output directory (default results/check/<trajectory name>)")
    p.add_argument("-q", "--quiet", action="store_true", help="no file list")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("bench", help="run the benchmarks, write results/benchmarks/latest.*")
    p.add_argument("--quick", action="store_true", help="smaller batches (under 2 minutes)")
    p.add_argument("-o", "--output", metavar="DIR", default="results/benchmarks")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("schema", help="print or write the JSON schema of the files")
    p.add_argument("-o", "--output", metavar="FILE")
    p.set_defaults(func=cmd_schema)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 failed solve, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    old_show = warnings.showwarning
    warnings.showwarning = _print_warning
    try:
        return args.func(args)
    except InputError as exc:
        if args.debug:
            traceback.print_exc()
        print(f"error: {exc}" if "\n" not in str(exc) else str(exc), file=sys.stderr)
        return EXIT_INPUT
    except Rss6optError as exc:
        if args.debug:
            traceback.print_exc()
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("interrupted; results written so far are complete, nothing half-written",
              file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: say so in one line, traceback with --debug
        if args.debug:
            traceback.print_exc()
        print(f"internal error: {type(exc).__name__}: {exc} (run with --debug for the "
              "traceback and report it)", file=sys.stderr)
        return EXIT_FAILED
    finally:
        warnings.showwarning = old_show


def console_main() -> None:  # pragma: no cover - entry point
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    console_main()
