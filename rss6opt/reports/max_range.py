"""Files of ``max_range`` problems and the jobs for ``solve`` and ``compare``."""

from __future__ import annotations

from pathlib import Path

from ..formulations import range_problem
from ..jobs import register_job
from ..plots import max_range as plots
from ..results import (
    markdown_table,
    write_csv_atomic,
    write_json_atomic,
    write_result,
    write_text_atomic,
)
from ..solve import Result
from .max_range_summary import summary_markdown

COLUMNS = ["formulation", "status", "verified", "objective", "theta_min_mean", "theta_max_mean",
           "min_j1_margin", "min_det_margin", "samples", "variables", "constraints", "solve_s",
           "verify_s"]
HEADERS = ["formulation", "status", "verified", "Σλ(θmax−θmin)", "mean θmin", "mean θmax",
           "min J1 margin", "min det margin", "samples", "NLP vars", "NLP cons", "solve s",
           "verify s"]

FORMATS = {"objective": ".6f", "theta_min_mean": ".6f", "theta_max_mean": ".6f",
           "min_j1_margin": ".6g", "min_det_margin": ".4g", "solve_s": ".1f", "verify_s": ".1f"}

STUDY_COLUMNS = ["formulation", "sobol", "samples", "status", "theta_max_mean",
                 "bound_difference", "ipopt_iterations", "constraints_in_ipopt", "wall_s",
                 "cpu_s", "us_per_sample"]
STUDY_HEADERS = ["formulation", "Sobol", "samples K", "status", "mean θmax (rad)",
                 "max Δ bound (rad)", "IPOPT iterations", "constraints in IPOPT", "wall s",
                 "CPU s", "µs per sample"]
STUDY_FORMATS = {"theta_max_mean": ".9f", "bound_difference": ".2g", "wall_s": ".3g",
                 "cpu_s": ".3g", "us_per_sample": ".4g"}


def report_solve(result: Result, problem: range_problem.RangeProblem, out_dir: Path
                 ) -> list[Path]:
    """``result.json``, ``summary.md`` and the PNGs of one max_range solve."""
    out_dir = Path(out_dir)
    # The robot's parameter hash lets Robot.attach_range refuse a range of another robot.
    files = [write_result(out_dir, "max_range", problem.config, result,
                          extra={"robot_parameter_hash":
                                 problem.spec.robot.geometry.parameter_hash})]
    v = result.values
    if "theta_min" in v:
        name = problem.config.name
        files.append(plots.ranges_figure(v, out_dir / "ranges.png",
                                         f"{name}: proper motion range per chain "
                                         f"({v['formulation']}, verified={v['verified']})"))
        f = plots.worst_path_figure(v, out_dir / "worst_path.png",
                                    f"{name}: margins from home to the worst θ of the box")
        if f:
            files.append(f)
        f = plots.history_figure(v, out_dir / "exchange_history.png",
                                 f"{name}: exchange rounds")
        if f:
            files.append(f)
        f = plots.limits_figure(v, out_dir / "limits.png",
                                f"{name}: proper, singular and unreachable shares")
        if f:
            files.append(f)
        files.append(write_text_atomic(out_dir / "summary.md", summary_markdown(
            result, name, problem.spec.robot.name)))
    if v.get("certificate"):
        files += write_certificate(v["certificate"], out_dir, problem.config.name)
    return files


def write_certificate(doc: dict, out_dir: Path, name: str) -> list[Path]:
    """``certificate.json`` and ``certificate.png`` of a certificate run."""
    files = [write_json_atomic(Path(out_dir) / "certificate.json", doc)]
    f = plots.certificate_figure(doc, Path(out_dir) / "certificate.png",
                                 f"{name}: interval certificate of the range")
    if f:
        files.append(f)
    return files


def report_compare(result: Result, problem: range_problem.RangeProblem, out_dir: Path
                   ) -> list[Path]:
    """``comparison.{json,md,csv,png}`` (and the sample study's CSV and PNG) of a max_range
    comparison."""
    out_dir = Path(out_dir)
    files = [write_result(out_dir, "max_range.compare", problem.config, result,
                          name="comparison.json")]
    rows = result.values["rows"]
    files.append(write_csv_atomic(out_dir / "comparison.csv", rows, COLUMNS))
    spec = problem.spec
    md = [f"# Max-range formulations compared: {problem.config.name}\n\n",
          f"Robot '{spec.robot.name}', {'common' if spec.common else 'per-chain'} range, "
          f"weights {[float(w) for w in spec.weights]}, margins J1 ≥ {spec.j1_margin:g}, det J2 ≥ "
          f"{spec.det_margin:g}. Every box is verified the same way (corners + "
          f"{problem.config.verification.sobol} Sobol points by DK continuation from home, "
          "then local worst-case NLPs). Wall times on this machine, same run.\n\n",
          markdown_table(rows, COLUMNS, HEADERS, FORMATS),
          f"\n{result.reason}\n"]
    study = result.values.get("sample_study")
    if study:
        md += _study_markdown(study)
        files.append(write_csv_atomic(out_dir / "sample_study.csv", study["rows"],
                                      STUDY_COLUMNS))
        files.append(plots.sample_study_figure(
            study, out_dir / "sample_study.png",
            f"{problem.config.name}: solve time by sample count"))
    files.append(write_text_atomic(out_dir / "comparison.md", "".join(md)))
    files.append(plots.comparison_figure(rows, out_dir / "comparison.png",
                                         f"{problem.config.name}: formulations compared"))
    return files


def _study_markdown(study: dict) -> list[str]:
    exps = [f"{k.removeprefix('growth_exponent_')} {v:.2f}" for k, v in study.items()
            if k.startswith("growth_exponent_")]
    return ["\n## Sample-count study\n\n",
            f"Each formulation alone on the same {study['sample_set']} (no verification); wall "
            "and CPU seconds of the whole call (start poses, build, solve) in one run on this "
            "machine. `max Δ bound`: largest difference of the 12 bounds between the two "
            "formulations on the same samples. sampled_nlp stops at "
            f"{study['full_space_max']} Sobol points (its solve takes minutes above).\n\n",
            markdown_table(study["rows"], STUDY_COLUMNS, STUDY_HEADERS, STUDY_FORMATS),
            f"\nGrowth exponents of wall time in K (log-log slope): {', '.join(exps)}.\n"]


register_job("max_range", range_problem.build, range_problem.solve, report_solve)
register_job("max_range", range_problem.build, range_problem.compare, report_compare,
             comparison=True)
