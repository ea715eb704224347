# Every DK formulation on the same theta set: the IK angles of random reachable poses of the paper
# robot at four distances from home, each solved from the home pose.
# `python -m rss6opt compare problems/compare_dk.yaml` writes results/compare_dk/comparison.{md,csv,png}.
kind: direct_kinematics
robot: robots/paper.yaml
sampling:
  count: 100                      # poses per distance
  distances: [0.25, 0.5, 1.0, 1.4]
  box:                            # pose offsets at distance 1: home + d * box * (random unit vector)
    position: [40, 40, 30]        # mm
    orientation: [0.2, 0.2, 0.25] # rad (roll, pitch, yaw)
  seed: 1
method: quasi_gough_newton        # used by `solve`; `compare` runs `methods`
methods: [quasi_gough_newton, quasi_gough_ipopt, theta_space, scipy_least_squares]
method_options:
  quasi_gough_ipopt: {lock_working_mode: false, lock_assembly_mode: false}
  theta_space: {max_step: 0.05}
