"""Files of ``direct_kinematics`` problems and the jobs for ``solve`` and ``compare``."""

from __future__ import annotations

from pathlib import Path

from ..formulations import dk_problem
from ..jobs import register_job
from ..plots import direct_kinematics as plots
from ..results import markdown_table, write_csv_atomic, write_result, write_text_atomic
from ..solve import Result

COMPARE_COLUMNS = ["method", "n", "success_rate", "correct_rate", "wrong_solution_rate",
                   "failed_rate", "false_success", "median_iterations", "median_us", "p95_us"]
COMPARE_HEADERS = ["method", "n", "success", "correct", "wrong solution", "failed",
                   "false success", "median iter", "median µs", "p95 µs"]


def report_solve(result: Result, problem: dk_problem.DKProblem, out_dir: Path) -> list[Path]:
    """``result.json`` of a direct_kinematics solve."""
    return [write_result(out_dir, "direct_kinematics", problem.config, result)]


def report_compare(result: Result, problem: dk_problem.DKProblem, out_dir: Path) -> list[Path]:
    """``comparison.{json,md,csv,png}`` and the by-distance table of a DK comparison."""
    out_dir = Path(out_dir)
    files = [write_result(out_dir, "direct_kinematics.compare", problem.config, result,
                          name="comparison.json")]
    rows = result.values["rows"]
    files.append(write_csv_atomic(out_dir / "comparison.csv", rows, COMPARE_COLUMNS))
    by_d = result.values["by_distance"]
    if by_d:
        files.append(write_csv_atomic(out_dir / "comparison_by_distance.csv", by_d,
                                      ["distance"] + COMPARE_COLUMNS))
    md = [f"# DK formulations compared: {problem.config.name}\n",
          f"{len(problem.thetas)} crank-angle vectors from random reachable poses of robot "
          f"'{problem.robot.name}' (home modes), each solved from the home pose. "
          "*correct*: the known pose to "
          f"{dk_problem.TRUE_POSE_TOL_MM:g} mm; *wrong solution*: a valid pose other than the "
          "known one; *false success*: reported success that is not the known pose. Times are "
          "wall time per solve through Python (CasADi/IPOPT/scipy calls and conversions "
          "included), measured in this run on the same machine.\n",
          markdown_table(rows, COMPARE_COLUMNS, COMPARE_HEADERS)]
    if by_d:
        md += ["\n## By distance from home\n",
               "Distance 1 is the pose box of the problem file "
               f"(position ±{list(problem.config.sampling.box.position)} mm, orientation "
               f"±{list(problem.config.sampling.box.orientation)} rad).\n",
               markdown_table(by_d, ["distance"] + COMPARE_COLUMNS,
                              ["distance"] + COMPARE_HEADERS)]
    files.append(write_text_atomic(out_dir / "comparison.md", "".join(md)))
    files += plots.comparison_figures(result, out_dir)
    return files


register_job("direct_kinematics", dk_problem.build, dk_problem.solve, report_solve)
register_job("direct_kinematics", dk_problem.build, dk_problem.compare, report_compare,
             comparison=True)
