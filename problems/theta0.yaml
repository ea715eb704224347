# Initial crank angles theta0 of the paper's robot (paper Section 4.1, Eq. 15-16, Figs. 12-14).
#
# Pose set: the boundary of the available workspace U at every orientation of the reachable
# workspace U_R of problems/workspace_reachable.yaml (tilt <= 2 deg, yaw +-3 deg, 39 orientations;
# CHOSEN HERE, the paper does not state its set), refined boundary points on a 2 mm grid. A crank
# angle has no interior extremum over U (row i of J2 never vanishes), so the boundary holds the
# extremes, as the paper's search trajectories on the surface of U_R.
# Branch: the robot's working mode [+, -, +, -, +, -] (SPEC.md's default reading).
# The paper's answer [-pi/3, -pi/3, pi, pi, pi/3, pi/3] (also the robot file's theta0) is a grid
# answer with step pi/3: `reference` asks for that comparison, and its grid_step for the answer
# of the same pose set on that coarse grid (reference_comparison.coarse_grid_theta0).
# Robot: problems/robots/paper.yaml (Table 1 corrected, l_TB = 55, l_AT = 250 assumed).
#
# Run: python -m rss6opt solve problems/theta0.yaml   (writes results/theta0/)
kind: theta0
description: theta0 of the paper robot over U_R (2 deg tilt cone, +-3 deg yaw), lambda = 0.5
robot: robots/paper.yaml
pose_set:
  workspace:
    region: {center: home, x: [-80, 90], y: [-80, 80], z: [-48, 32]}
    orientation_set:
      tilt_cone:
        max_tilt: {deg: 2}
        yaw: [{deg: -3}, {deg: 3}]
        grid: {tilt: 2, azimuth: 6, yaw: 3}
    sampling:
      grid: {step: 2.0}
    evaluation: {backend: casadi_jit}
  use: boundary
lambda: 0.5
grid_step: {deg: 0.5}
refine: true
branch_reading: working_mode
reference:
  theta0: {deg: [-60, -60, 180, 180, 60, 60]}
  source: paper Section 4.1 (lambda = 0.5)
  grid_step: {deg: 60}
  note: this robot has l_TB = 55, l_AT = 250 assumed (SPEC.md) and its own pose set
