# The 6-RSS robot of the paper (Section 4, Table 1, Figs. 9-10), with SPEC.md's corrections.
#
# Corrected Table 1 values (SPEC.md): the paper prints B1 = B6 = (221.4, 104.5), B2 = (20.2, -224)
# and B5 = (-20.2, -224). The A points and B3/B4 have a 3-fold symmetry with mirror lines through
# the x axis (A on a 220.8 mm circle, B on a 244.8 mm circle, each B 28.2 deg from its A); the
# printed B1, B2 and B5 break it. Restored here: B1 = (221.4, -104.5), B2 = (-20.2, -244.0),
# B5 = (-20.2, 244.0), so every chain is the 120 deg rotation or the mirror image of chain 1.
# The printed table is kept as tests/fixtures/paper_table1_as_printed.yaml.
#
# ASSUMED: the paper gives no crank or rod length. rss6opt uses l_TB = 55 mm and l_AT = 250 mm
# (the symmetric proper range depends mainly on l_TB, and 55 mm lands near the paper's
# +-0.9948 rad). Any comparison with the paper's numbers carries this assumption.
#
# theta0 is the paper's optimum of Section 4.1 (lambda = 0.5): [-pi/3, -pi/3, pi, pi, pi/3, pi/3].
name: paper
description: 6-RSS robot of the paper, Table 1 corrected (SPEC.md); l_TB = 55, l_AT = 250 assumed
units: {length: mm, angle: rad}
geometry:
  all_chains:
    axis: [0, 0, 1]
    crank_length: 55
    rod_length: 250
  chains:
    - {platform_joint: [131.3, -177.5, 0], base_joint: [221.4, -104.5, 0], theta0: {deg: -60}}
    - {platform_joint: [88.0, -202.5, 0],  base_joint: [-20.2, -244.0, 0], theta0: {deg: -60}}
    - {platform_joint: [-219.4, -25.0, 0], base_joint: [-201.2, -139.5, 0], theta0: {deg: 180}}
    - {platform_joint: [-219.4, 25.0, 0],  base_joint: [-201.2, 139.5, 0],  theta0: {deg: 180}}
    - {platform_joint: [88.0, 202.5, 0],   base_joint: [-20.2, 244.0, 0],   theta0: {deg: 60}}
    - {platform_joint: [131.3, 177.5, 0],  base_joint: [221.4, 104.5, 0],   theta0: {deg: 60}}
# Newton DK at theta = 0 from this guess gives the home pose
# [0.042790, 0, 219.169107, 0, -2.848e-05, 0] with sign(J1) = [+, -, +, -, +, -], det J2 < 0.
home_guess: [0, 0, 200, 0, 0, 0]
working_mode: [+1, -1, +1, -1, +1, -1]
