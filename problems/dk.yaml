# Direct kinematics of a few crank-angle vectors of the paper robot, by quasi-Gough Newton
# from the home pose. `python -m rss6opt solve problems/dk.yaml` writes results/dk/result.json.
kind: direct_kinematics
robot: robots/paper.yaml
method: quasi_gough_newton        # or quasi_gough_ipopt, theta_space, scipy_least_squares
options: {max_iter: 20}           # method options (see README: Direct kinematics)
guess: home                       # start pose of every solve
theta:                            # rad, relative to theta0 (or {deg: x} per angle)
  - [0, 0, 0, 0, 0, 0]
  # SPEC.md's two reference rows (their poses are home + [5,-3,4,0.02,-0.01,0.03] and
  # home + [-8,6,-5,-0.03,0.02,-0.04])
  - [0.136077627, 0.167324282, 0.091298752, 0.274688572, -0.325053948, 0.33954866]
  - [-0.198154073, -0.190800563, -0.225111441, -0.374838275, 0.469163528, -0.407687872]
  - [0.3, 0.3, 0.3, 0.3, 0.3, 0.3]
  - [-0.5, 0.5, -0.5, 0.5, -0.5, 0.5]
  - [{deg: 20}, {deg: -10}, {deg: 5}, {deg: 0}, {deg: -15}, {deg: 25}]
