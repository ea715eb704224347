# Constant-orientation workspaces of the paper's robot (paper Section 3.1, Figs. 3 and 4).
#
# The paper shows two constant-orientation workspaces ("I" and "II") but does not give their
# orientations. CHOSEN HERE (not from the paper): I = level platform [0, 0, 0]; II = roll 1 deg,
# pitch -1 deg, yaw 3 deg. The robot is problems/robots/paper.yaml (Table 1 corrected, l_TB = 55,
# l_AT = 250 assumed: see that file).
#
# Run: python -m rss6opt solve problems/workspace.yaml   (writes results/workspace/)
kind: workspace
description: constant-orientation workspaces I and II of the paper robot (orientations chosen)
robot: robots/paper.yaml
region:                     # mm relative to the centre; contains the whole workspace
  center: home
  x: [-75, 85]
  y: [-72, 72]
  z: [-45, 30]
orientations:
  - {label: "workspace I", rpy: [0, 0, 0]}
  - {label: "workspace II", rpy: [{deg: 1}, {deg: -1}, {deg: 3}]}
sampling:
  grid: {step: 1.0}         # mm, the paper's fixed-interval method
  monte_carlo: {count: 262144, replicates: 16, seed: 1}
