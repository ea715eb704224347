# Reachable workspace U_R of the paper's robot (paper Section 4.1, Fig. 11): the platform
# positions reachable with at least one orientation of the set below.
#
# The paper does not state its orientation set. CHOSEN HERE: the platform z axis tilted by at most
# 2 deg in any direction and turned by at most 3 deg about it (tilt-and-torsion angles), sampled on
# a grid that is symmetric under the robot's 120 deg rotations and mirrors. U_R is computed as the
# union over these 39 sampled orientations (an inner approximation of the union over the cone).
# Robot: problems/robots/paper.yaml (Table 1 corrected, l_TB = 55, l_AT = 250 assumed).
#
# Run: python -m rss6opt solve problems/workspace_reachable.yaml   (writes results/workspace_reachable/)
kind: workspace
description: reachable workspace U_R of the paper robot over a 2 deg tilt cone and +-3 deg yaw
robot: robots/paper.yaml
region:
  center: home
  x: [-80, 90]
  y: [-80, 80]
  z: [-48, 32]
orientation_set:
  tilt_cone:
    max_tilt: {deg: 2}
    yaw: [{deg: -3}, {deg: 3}]
    grid: {tilt: 2, azimuth: 6, yaw: 3}   # (1 + 2*6) tilts/azimuths x 3 yaws = 39 orientations
sampling:
  grid: {step: 2.0}
  monte_carlo: {count: 131072, replicates: 16, seed: 2}
evaluation:
  backend: casadi_jit       # compiled with the system C compiler (gcc); 'casadi' needs none
