# Hand-written mutants of the verification paths: python tests/mutation/run.py applies each,
# runs its tests and writes results/mutation.md. tests/test_mutation_list.py (in CI) checks that
# every `old` text still occurs exactly once and that the tests exist: after editing a file,
# update its entries here (the text to break, not line numbers).
#
# issue: "12" = a survivor listed in issue #12; "12 weak" = a mutant that the test replaced in
# #12 missed (the new test kills it); "12 audit" = found by mutating the other verification
# paths one check at a time (killed by an old test, or by a test added for it).

# ---------------------------------------------------------------- the survivors of issue 12
- id: verify-ignores-det-margin
  issue: "12"
  file: rss6opt/formulations/max_range/verification.py
  old: "verified = n_fail == 0 and slack_j1 >= -tol and slack_det >= -tol"
  new: "verified = n_fail == 0 and slack_j1 >= -tol"
  why: a box whose det J2 margin is below the requirement would pass verification
  tests: [tests/test_max_range.py::test_verification_enforces_each_required_margin]

- id: range-status-stays-solved
  issue: "12"
  file: rss6opt/formulations/range_problem.py
  old: "status, reason = Status.NOT_VERIFIED, f\"{formulation}: {verification.reason}\""
  new: "reason = f\"{formulation}: {verification.reason}\""
  why: a box that fails verification would be reported solved (exit 0)
  tests: [tests/test_max_range.py::test_forced_wrong_per_chain_nlp_through_the_cli_is_not_verified]

- id: verify-refinement-comparison-flipped
  issue: "12"
  file: rss6opt/formulations/max_range/verification.py
  old: "if new and pt.margins[kind] < end_m[k, kind]:"
  new: "if new and pt.margins[kind] > end_m[k, kind]:"
  why: worst points found between the samples would be thrown away
  tests: [tests/test_max_range.py::test_refinement_keeps_what_the_worst_case_nlp_finds]

- id: dk-path-ignores-det-sign
  issue: "12"
  file: rss6opt/formulations/direct_kinematics/continuation.py
  old: "ok_modes = np.all(wm * j1s_new > -sign_tol) and am * det_new > -sign_tol"
  new: "ok_modes = np.all(wm * j1s_new > -sign_tol)"
  why: continuation would cross a parallel singularity into the other assembly mode
  tests: [tests/test_dk.py::test_dk_path_stops_at_the_parallel_singularity_of_the_80_220_design]

- id: dk-mode-check-ignores-assembly
  issue: "12"
  file: rss6opt/formulations/direct_kinematics/methods.py
  old: "if not np.array_equal(wm, ewm) or am != eam:"
  new: "if not np.array_equal(wm, ewm):"
  why: a DK answer in the other assembly mode would be reported as solved
  tests: [tests/test_dk.py::test_dk_from_the_mirrored_home_guess_is_wrong_solution]

- id: dk-finish-accepts-1000x-residual
  issue: "12"
  file: rss6opt/formulations/direct_kinematics/methods.py
  old: "if not converged or residual > 10 * tol:"
  new: "if not converged or residual > 1000 * tol:"
  why: poses that do not close the chains to the tolerance would count as solutions
  tests: [tests/test_dk.py::test_closure_residual_above_ten_times_the_tolerance_is_not_a_solution]

- id: theta0-lambda-halved
  issue: "12"
  file: rss6opt/formulations/theta0.py
  old: "return (r_max - r_min) + lam * np.abs(r_max + r_min)"
  new: "return (r_max - r_min) + 0.5 * lam * np.abs(r_max + r_min)"
  why: Eq. 16 with the wrong weight on the centring term picks other θ0 on coarse grids
  tests: [tests/test_theta0.py::test_eq16_hand_values]

- id: c-newton-loop-one-step-too-many
  issue: "12"
  file: rss6opt/codegen/templates/dk_driver.c.j2
  old: "if (!(r > tol) || k >= max_iter) break;"
  new: "if (!(r > tol) || k > max_iter) break;"
  why: the exported C DK would take max_iter + 1 steps, unlike the SX iteration it mirrors
  tests: [tests/test_codegen.py::test_c_newton_loop_takes_at_most_max_iter_steps,
          tests/test_codegen.py::test_compiled_dk_agrees_with_sx_on_1e4_inputs]

- id: positive-entries-accepts-zero
  issue: "12"
  file: rss6opt/config/base.py
  old: "if any(x <= 0 for x in value):"
  new: "if any(x < 0 for x in value):"
  why: zero weights, DK sampling distances and pose-box half-widths would be accepted
  tests: [tests/test_config.py::test_positive_entries_refuses_zero_and_negatives,
          tests/test_max_range.py::test_bad_max_range_files,
          tests/test_dk.py::test_bad_dk_problem_files]

- id: ik-jacobians-det-unscaled
  issue: "12 (gcc only before)"
  file: rss6opt/kinematics.py
  old: "det = ca.det(self.j2_expr(p, theta)) / self.characteristic_length**3"
  new: "det = ca.det(self.j2_expr(p, theta))"
  why: ik_jacobians would return det J2 in mm³ under the name det_j2_scaled
  tests: [tests/test_kinematics.py::test_ik_jacobians_batch_equals_numpy,
          tests/test_codegen.py::test_sx_functions_equal_numpy]

- id: ik-jacobians-branch-flipped
  issue: "12 (gcc only before)"
  file: rss6opt/kinematics.py
  old: |-
    theta = wrap_angle(psi + ca.sign(b) * alpha - self._theta0)
            j1, j1s = self.j1_expr(p, theta)
  new: |-
    theta = wrap_angle(psi - ca.sign(b) * alpha - self._theta0)
            j1, j1s = self.j1_expr(p, theta)
  why: ik_jacobians would solve the other IK branch (and paper_poses_in_theta_box looped forever)
  tests: [tests/test_kinematics.py::test_ik_jacobians_batch_equals_numpy,
          tests/test_codegen.py::test_sx_functions_equal_numpy]

# ---------------------------------------------------------------- weak tests replaced in 12
- id: dk-wrong-mode-labelled-failure
  issue: "12 weak (test_dk ~87)"
  file: rss6opt/formulations/direct_kinematics/methods.py
  old: "res.status = Status.WRONG_SOLUTION"
  new: "res.status = status_fail"
  why: a converged pose in another mode would be reported as a solver failure
  tests: [tests/test_dk.py::test_dk_status_says_what_the_answer_is]

- id: dk-path-bifurcation-chain-off-by-one
  issue: "12 weak (test_dk ~148)"
  file: rss6opt/formulations/direct_kinematics/continuation.py
  old: "bad = [i + 1 for i in range(6) if wm[i] * j1s_new[i] <= -sign_tol]"
  new: "bad = [i for i in range(6) if wm[i] * j1s_new[i] <= -sign_tol]"
  why: the refusal would name the wrong chain (0-based)
  tests: [tests/test_dk.py::test_dk_path_refuses_crossing_a_bifurcation]

- id: enumerate-dk-starts-in-half-the-box
  issue: "12 weak (test_dk ~171)"
  file: rss6opt/formulations/direct_kinematics/enumeration.py
  old: "starts = centre + (2 * u - 1) * half"
  new: "starts = centre + u * half"
  why: starts only in the upper half of the pose box, so the solutions below the base are missed
  tests: [tests/test_dk.py::test_enumerate_dk_at_zero]

- id: theta0-refine-wrong-candidates
  issue: "12 weak (test_theta0 ~170/185)"
  file: rss6opt/formulations/theta0.py
  old: "up = srt[::-1][:n]"
  new: "up = srt[:n]"
  why: the epigraph NLP would bound the wrong angles, so refinement silently keeps the grid
  tests: [tests/test_theta0.py::test_refinement_reaches_the_closed_form_optimum_of_its_cell]

- id: sampled-nlp-ignores-weights
  issue: "12 weak (test_max_range ~123)"
  file: rss6opt/formulations/max_range/sampled_nlp.py
  old: "f = -ca.dot(ca.DM(spec.weights), hi_x - lo_x)"
  new: "f = -ca.sum1(hi_x - lo_x)"
  why: the per-chain range would ignore the λ_i of Eq. 17
  tests: [tests/test_max_range.py::test_per_chain_unequal_weights_solve_and_verify]

- id: workspace-verdict-drops-volume-check
  issue: "12 weak (test_workspace ~76)"
  file: rss6opt/formulations/workspace/problem.py
  old: "if v.get(\"agree_within_error_bars\") is False:"
  new: "if False:"
  why: a workspace whose grid and Monte Carlo volumes disagree would be reported solved
  tests: [tests/test_workspace.py::test_monte_carlo_disagreeing_with_the_grid_is_not_verified]

- id: clipped-faces-axis-mixup
  issue: "12 weak (test_workspace clipping)"
  file: rss6opt/formulations/workspace/shapes.py
  old: "a = np.moveaxis(inside, ax, 0)"
  new: "a = np.moveaxis(inside, 0, ax)"
  why: the faces a clipped workspace touches would be named wrongly (y and z swapped)
  tests: [tests/test_workspace.py::test_clipped_faces_by_hand]

# ---------------------------------------------------------------- audit: max range
- id: verify-ignores-failed-paths
  issue: "12 audit"
  file: rss6opt/formulations/max_range/verification.py
  old: "n_fail = int(np.sum(~ok)) + sum(not p.on_home_branch for p in refined)"
  new: "n_fail = sum(not p.on_home_branch for p in refined)"
  why: points unreachable from home would not fail verification
  tests: [tests/test_max_range.py::test_verification_rejects_a_slightly_larger_box,
          tests/test_max_range.py::test_forced_wrong_per_chain_nlp_through_the_cli_is_not_verified]

- id: verify-ignores-j1-margin
  issue: "12 audit"
  file: rss6opt/formulations/max_range/verification.py
  old: "verified = n_fail == 0 and slack_j1 >= -tol and slack_det >= -tol"
  new: "verified = n_fail == 0 and slack_det >= -tol"
  why: a box whose J1 margin is below the requirement would pass verification
  tests: [tests/test_max_range.py::test_verification_enforces_each_required_margin]

- id: check-home-off-by-sign
  issue: "12 audit"
  file: rss6opt/formulations/max_range/spec.py
  old: "short = [k for k in range(7) if m[k] < spec.required[k]]"
  new: "short = [k for k in range(7) if m[k] < 0]"
  why: margins that fail already at home would not be reported as infeasible
  tests: [tests/test_max_range.py::test_infeasible_margins_exit_1_and_say_why]

- id: exchange-keeps-the-better-point
  issue: "12 audit"
  file: rss6opt/formulations/max_range/exchange.py
  old: "points.append(pt if pt.margins[kind] <= scan_pt.margins[kind] else scan_pt)"
  new: "points.append(pt if pt.margins[kind] >= scan_pt.margins[kind] else scan_pt)"
  why: the worst-case search would report the less violated of the scan and NLP points
  tests: [tests/test_max_range.py::test_worst_case_search_keeps_the_lower_of_scan_and_nlp]

- id: exchange-ignores-scan-path-failures
  issue: "12 audit"
  file: rss6opt/formulations/max_range/exchange.py
  old: "for k in np.flatnonzero(~out[\"success\"]):"
  new: "for k in np.flatnonzero(~out[\"success\"])[:0]:"
  why: box points that continuation cannot reach would never be added as samples
  tests: [tests/test_max_range.py::test_forced_wrong_sampled_nlp_is_caught_and_exchange_repairs]

- id: bisection-ignores-j1-margin
  issue: "12 audit"
  file: rss6opt/formulations/max_range/spec.py
  old: "short = (min_j1 < spec.j1_margin - tol) | (min_det < spec.det_margin - tol)"
  new: "short = (min_j1 < -tol) | (min_det < spec.det_margin - tol)"
  why: bisection would accept boxes up to the bifurcation itself
  tests: [tests/test_max_range.py::test_bisection_check_is_the_verification_rule]

- id: bisection-ignores-det-margin
  issue: "12 audit"
  file: rss6opt/formulations/max_range/spec.py
  old: "short = (min_j1 < spec.j1_margin - tol) | (min_det < spec.det_margin - tol)"
  new: "short = (min_j1 < spec.j1_margin - tol) | (min_det < -tol)"
  why: bisection would accept boxes up to the parallel singularity itself
  tests: [tests/test_max_range.py::test_bisection_check_is_the_verification_rule]

# ---------------------------------------------------------------- audit: DK continuation
- id: dk-paths-lockstep-ignores-det-sign
  issue: "12 audit"
  file: rss6opt/formulations/direct_kinematics/continuation.py
  old: "& np.all(wm[:, None] * j1s > -sign_tol, axis=0) & (am * det > -sign_tol))"
  new: "& np.all(wm[:, None] * j1s > -sign_tol, axis=0))"
  why: the batched continuation would follow a branch with the other sign of det J2
  tests: [tests/test_dk.py::test_dk_paths_lockstep_refuses_steps_on_the_other_det_sign,
          tests/test_dk.py::test_dk_path_stops_at_the_parallel_singularity_of_the_80_220_design]

- id: dk-path-ignores-start-mode
  issue: "12 audit"
  file: rss6opt/formulations/direct_kinematics/continuation.py
  old: "            and (1 if det > 0 else -1) == assembly_mode)"
  new: "            )"
  why: a path asked to follow the home modes would start from a pose in the other assembly mode
  tests: [tests/test_dk.py::test_dk_path_refuses_a_start_outside_the_requested_mode]

- id: dk-path-ignores-jumps
  issue: "12 audit"
  file: rss6opt/formulations/direct_kinematics/continuation.py
  old: "ok_jump = corr <= jump_ratio * pred + CONT_JUMP_SLACK"
  new: "ok_jump = True"
  why: a corrector that lands on another branch would be accepted
  tests: [tests/test_dk.py::test_dk_path_refuses_a_corrector_that_moves_more_than_the_predictor]

- id: dk-paths-lockstep-ignores-jumps
  issue: "12 audit"
  file: rss6opt/formulations/direct_kinematics/continuation.py
  old: "& (corr <= jump_ratio * pred + CONT_JUMP_SLACK)"
  new: "& (corr >= 0)"
  why: the batched continuation would accept a corrector that lands on another branch
  tests: [tests/test_dk.py::test_dk_path_refuses_a_corrector_that_moves_more_than_the_predictor]

# ---------------------------------------------------------------- audit: workspace
- id: workspace-reach-margin-slack
  issue: "12 audit"
  file: rss6opt/formulations/workspace/margins.py
  old: "reach = 1 - ca.fabs(c)"
  new: "reach = 1.01 - ca.fabs(c)"
  why: positions 1 % beyond a chain's reach would count as inside
  tests: [tests/test_workspace.py::test_every_inside_node_closes_with_its_ik_angles]

- id: workspace-limits-on-either-branch
  issue: "12 audit"
  file: rss6opt/formulations/workspace/margins.py
  old: "lim = ca.if_else(b > 0, lim_plus, lim_minus)"
  new: "lim = ca.fmax(lim_plus, lim_minus)"
  why: θ limits would be met by either IK branch instead of the requested one
  tests: [tests/test_workspace.py::test_theta_limits_apply_to_the_requested_branch]

- id: workspace-verdict-ignores-clipping
  issue: "12 audit"
  file: rss6opt/formulations/workspace/problem.py
  old: "if s[\"clipped_faces\"] and not built.spec.region.allow_clipping:"
  new: "if False:"
  why: a workspace cut by the sampling region would be reported solved
  tests: [tests/test_workspace.py::test_clipped_region_is_reported_not_verified]

- id: workspace-closure-check-loose
  issue: "12 audit"
  file: rss6opt/formulations/workspace/problem.py
  old: "if cc.get(\"samples\") and (cc[\"max_abs_residual_mm\"] > 1e-8"
  new: "if cc.get(\"samples\") and (cc[\"max_abs_residual_mm\"] > 1e-2"
  why: inside nodes whose IK angles do not close the chains would pass the self-check
  tests: [tests/test_workspace.py::test_monte_carlo_disagreeing_with_the_grid_is_not_verified]

# ---------------------------------------------------------------- audit: θ0
- id: theta0-coverage-always-true
  issue: "12 audit"
  file: rss6opt/formulations/theta0_problem.py
  old: "return excess <= w, excess"
  new: "return True, excess"
  why: inside nodes needing a crank angle outside the θ0 range would not fail the check
  tests: [tests/test_theta0.py::test_whole_workspace_coverage_check_by_hand]

# ---------------------------------------------------------------- audit: codegen, config
- id: codegen-compiled-falls-back-silently
  issue: "12 audit"
  file: rss6opt/codegen/build.py
  old: |-
    if backend == "compiled":
                raise
  new: |-
    if backend == "never":
                raise
  why: backend compiled would fall back to SX instead of raising when the build fails
  tests: [tests/test_codegen.py::test_fast_functions_fall_back_without_compiler]

- id: codegen-cache-key-without-source
  issue: "12 audit"
  file: rss6opt/codegen/build.py
  old: "key = hashlib.sha256((source + \"\\0\" + \" \".join(flags)).encode()).hexdigest()[:10]"
  new: "key = hashlib.sha256((\" \".join(flags)).encode()).hexdigest()[:10]"
  why: a changed Function would be served a stale compiled library from the cache
  tests: [tests/test_codegen.py::test_compiled_cache_key_hashes_the_source]

- id: positive-length-accepts-zero
  issue: "12 audit"
  file: rss6opt/config/base.py
  old: "if length <= 0.0:"
  new: "if length < 0.0:"
  why: a zero crank or rod length would be accepted
  tests: [tests/test_config.py::test_malformed_robot_file]

# ---------------------------------------------------------------- audit: DK IPOPT, θ0 refine
- id: ipopt-dk-lock-drops-j1-margin
  issue: "12 audit"
  file: rss6opt/formulations/direct_kinematics/methods.py
  old: "lbg += [j1_margin] * 6"
  new: "lbg += [0.0] * 6"
  why: the mode-locked IPOPT DK would accept poses closer to a bifurcation than asked
  tests: [tests/test_dk.py::test_locked_ipopt_never_leaves_home_modes]

- id: theta0-refine-keeps-a-worse-nlp-answer
  issue: "12 audit"
  file: rss6opt/formulations/theta0.py
  old: "kept = (not res.success) or value > grid_value"
  new: "kept = not res.success"
  why: a refinement worse than the grid's best (its exact Eq. 16 value) would replace it
  tests: [tests/test_theta0.py::test_refinement_reaches_the_closed_form_optimum_of_its_cell]

# ---------------------------------------------------------------- issue 15: passive joints and export
- id: passive-beta-sign
  issue: '15'
  file: rss6opt/passive.py
  old: beta = ca.atan2(d[0], ca.sqrt(d[1] ** 2 + d[2] ** 2))
  new: beta = ca.atan2(-d[0], ca.sqrt(d[1] ** 2 + d[2] ** 2))
  why: the base-side joint's second angle has the wrong sign
  tests:
  - tests/test_passive.py
- id: passive-rod-order
  issue: '15'
  file: rss6opt/passive.py
  old: RD = RC @ _rx(alpha) @ _ry(beta)
  new: RD = RC @ _ry(beta) @ _rx(alpha)
  why: the rod frame composes the two spherical-joint rotations in the wrong order
  tests:
  - tests/test_passive.py
- id: passive-rod-quat-order
  issue: '15'
  file: rss6opt/passive.py
  old: q_rod = quat_mul(_axis_quat(0, alpha), _axis_quat(1, beta))
  new: q_rod = quat_mul(_axis_quat(1, beta), _axis_quat(0, alpha))
  why: the rod-joint quaternion composes its rotations in the wrong order
  tests:
  - tests/test_passive.py
- id: passive-platform-quat-order
  issue: '15'
  file: rss6opt/passive.py
  old: q_Q = quat_mul(_quat_conj(quat_mul(qC, q_rod)), q_R)
  new: q_Q = quat_mul(_quat_conj(quat_mul(q_rod, qC)), q_R)
  why: the platform-side joint rotation is composed in the wrong order
  tests:
  - tests/test_passive.py
- id: passive-xyz-c-sign
  issue: '15'
  file: rss6opt/passive.py
  old: c = ca.atan2(-R[0, 1], R[0, 0])
  new: c = ca.atan2(R[0, 1], R[0, 0])
  why: the third x-y-z angle of the platform-side joint has the wrong sign
  tests:
  - tests/test_passive.py
- id: passive-rod-end-length
  issue: '15'
  file: rss6opt/passive.py
  old: out["rod_end"].append(T[:, i] + g.rod_lengths[i] * RD[:, 2])
  new: out["rod_end"].append(T[:, i] + g.crank_lengths[i] * RD[:, 2])
  why: the rod end is placed at the crank length instead of the rod length
  tests:
  - tests/test_passive.py
- id: robot-passive-no-closure-check
  issue: '15'
  file: rss6opt/robot.py
  old: bad = [i + 1 for i in range(6) if not abs(closure[i]) <= tol]
  new: bad = []
  why: passive joints of an open configuration are returned without error
  tests:
  - tests/test_passive.py
- id: mjcf-rod-no-home-offset
  issue: '15'
  file: rss6opt/export/model.py
  old: out[f"rod{c.index}"] = quat_relative(c.rod_quat_home, pj.rod_joint_quaternions[i])
  new: out[f"rod{c.index}"] = pj.rod_joint_quaternions[i]
  why: MuJoCo rod ball joints carry absolute instead of home-relative rotations
  tests:
  - tests/test_export.py
- id: mjcf-platform-no-home-offset
  issue: '15'
  file: rss6opt/export/model.py
  old: out["platform"] = quat_relative(model.platform_quat_home, pj.platform_joint_quaternions[0])
  new: out["platform"] = pj.platform_joint_quaternions[0]
  why: the MuJoCo platform ball joint carries an absolute rotation
  tests:
  - tests/test_export.py
- id: urdf-rod-no-home-offset
  issue: '15'
  file: rss6opt/export/model.py
  old: da, db = wrap(pj.rod_angles[i] - c.rod_angles_home)
  new: da, db = wrap(pj.rod_angles[i])
  why: URDF rod joints carry absolute instead of home-relative angles
  tests:
  - tests/test_export.py
- id: urdf-platform-offset-sign
  issue: '15'
  file: rss6opt/export/model.py
  old: dx, dy, dz = wrap(pj.platform_joint_xyz[0] - model.platform_xyz_home)
  new: dx, dy, dz = wrap(pj.platform_joint_xyz[0] + model.platform_xyz_home)
  why: URDF platform joint angles offset by the home angle with the wrong sign
  tests:
  - tests/test_export.py
- id: mjcf-platform-body-offset
  issue: '15'
  file: rss6opt/export/model.py
  old: platform_pos_in_rod1_m=np.array([0.0, 0.0, L1]) - Q0 @ chains[0].platform_joint_m,
  new: platform_pos_in_rod1_m=np.array([0.0, 0.0, L1]) + Q0 @ chains[0].platform_joint_m,
  why: the MJCF platform body is placed on the wrong side of rod 1's end
  tests:
  - tests/test_export.py
- id: mjcf-drop-a-loop
  issue: '15'
  file: rss6opt/export/templates/mjcf.xml.j2
  old: '{% for c in chains if c.index > 1 %}'
  new: '{% for c in chains if c.index > 2 %}'
  why: one loop-closing connect constraint is missing from the MJCF
  tests:
  - tests/test_export.py
- id: mjcf-no-actuator-damping
  issue: '15'
  file: rss6opt/export/mjcf.py
  old: kp, kv = inertia * omega**2, 2 * inertia * omega
  new: kp, kv = inertia * omega**2, 0.002 * inertia * omega
  why: the position actuators are almost undamped (the settle test must notice)
  tests:
  - tests/test_export.py
- id: mjcf-soft-loops
  issue: '15'
  file: rss6opt/export/mjcf.py
  old: 'constraint_timeconst: float = 4.0'
  new: 'constraint_timeconst: float = 400.0'
  why: the loop constraints are 100x softer (the settle test must notice)
  tests:
  - tests/test_export.py
- id: mjcf-range-not-limits
  issue: '15'
  file: rss6opt/export/templates/mjcf.xml.j2
  old: axis="0 0 1" range="{{ c.theta_limits | vec }}"/>
  new: axis="0 0 1" range="-3.2 3.2"/>
  why: MJCF crank joint ranges ignore the motor limits
  tests:
  - tests/test_export.py
- id: mjcf-qpos-layout-order
  issue: '15'
  file: rss6opt/export/mjcf.py
  old: "        out.append((f\"rod{c.index}\", 4))\n        if c.index == 1:\n            out.append((\"\
    platform\", 4))"
  new: "        if c.index == 1:\n            out.append((\"platform\", 4))\n        out.append((f\"rod{c.index}\"\
    , 4))"
  why: the qpos layout puts the platform joint before rod 1
  tests:
  - tests/test_export.py
- id: urdf-rod-origin-home-angle
  issue: '15'
  file: rss6opt/export/templates/urdf.xml.j2
  old: rpy="{{ c.rod_angles_home[0] | num }} 0 0"/>
  new: rpy="0 0 0"/>
  why: the URDF rod joint origins lose the home angle
  tests:
  - tests/test_export.py
- id: urdf-platform-mount-offset
  issue: '15'
  file: rss6opt/export/urdf.py
  old: platform_offset=-model.chains[0].platform_joint_m)
  new: platform_offset=model.chains[0].platform_joint_m)
  why: the URDF platform is mounted with the wrong offset
  tests:
  - tests/test_export.py
- id: rpy-roll-from-matrix
  issue: '15'
  file: rss6opt/export/model.py
  old: roll = math.atan2(rest[2, 1], rest[1, 1])
  new: roll = math.atan2(R[2, 1], R[2, 2])
  why: roll is read from the matrix without handling gimbal lock
  tests:
  - tests/test_export.py
- id: export-theta-limits-unchecked
  issue: '15'
  file: rss6opt/export/files.py
  old: '            if not inside.all():'
  new: '            if False:'
  why: export --theta accepts angles outside the motor limits
  tests:
  - tests/test_export.py
- id: export-pose-dir-created-first
  issue: '15'
  file: rss6opt/export/files.py
  old: "    pj = configuration(robot, pose, theta, where=source)\n    out_dir = usable_dir(out_dir)"
  new: "    out_dir = usable_dir(out_dir)\n    pj = configuration(robot, pose, theta, where=source)"
  why: the output directory is created before the configuration is checked
  tests:
  - tests/test_export.py
- id: num-filter-precision
  issue: '15'
  file: rss6opt/export/render.py
  old: return "0.0" if x == 0 else repr(x)
  new: return "0.0" if x == 0 else f"{x:.6g}"
  why: numbers in the exported files are rounded to 6 digits
  tests:
  - tests/test_export.py

# ---------------------------------------------------------------- issue 16: the range problem on any robot
- id: sign-test-strict-in-dk-path
  issue: '16'
  file: rss6opt/formulations/direct_kinematics/continuation.py
  old: ok_modes = np.all(wm * j1s_new > -sign_tol) and am * det_new > -sign_tol
  new: ok_modes = np.all(wm * j1s_new > 0) and am * det_new > 0
  why: dk_path's sign test ignores the margin tolerance (a -1e-8 J1 margin counts as a crossing)
  tests:
  - tests/test_range_any_robot.py::test_the_sign_test_and_verify_use_the_tolerance
- id: sign-test-strict-in-dk-paths
  issue: '16'
  file: rss6opt/formulations/direct_kinematics/continuation.py
  old: '& np.all(wm[:, None] * j1s > -sign_tol, axis=0) & (am * det > -sign_tol))'
  new: '& np.all(wm[:, None] * j1s > 0, axis=0) & (am * det > 0))'
  why: dk_paths' lockstep sign test ignores the margin tolerance
  tests:
  - tests/test_range_any_robot.py::test_the_sign_test_and_verify_use_the_tolerance
- id: verify-drops-sign-tolerance
  issue: '16'
  file: rss6opt/formulations/max_range/verification.py
  old: evaluation=spec.evaluation, sign_tol=tol)
  new: evaluation=spec.evaluation)
  why: verification's continuation ignores margins.tolerance
  tests:
  - tests/test_range_any_robot.py::test_the_sign_test_and_verify_use_the_tolerance
- id: verify-j1-slack-without-tolerance
  issue: '16'
  file: rss6opt/formulations/max_range/verification.py
  old: verified = n_fail == 0 and slack_j1 >= -tol and slack_det >= -tol
  new: verified = n_fail == 0 and slack_j1 >= 0 and slack_det >= -tol
  why: verification needs a J1 margin at or above the requirement to the last bit (zero margins never
    verify)
  tests:
  - tests/test_range_any_robot.py::test_the_sign_test_and_verify_use_the_tolerance
- id: verify-det-shortfall-ignored-reachy
  issue: '16'
  file: rss6opt/formulations/max_range/verification.py
  old: verified = n_fail == 0 and slack_j1 >= -tol and slack_det >= -tol
  new: verified = n_fail == 0 and slack_j1 >= -tol
  why: a det J2 shortfall (what binds on Reachy Mini) passes verification
  tests:
  - tests/test_reachy_mini_range.py::test_det_j2_shortfall_is_reported_as_one
- id: spec-paths-drop-sign-tolerance
  issue: '16'
  file: rss6opt/formulations/max_range/spec.py
  old: "        return dk_paths(self.robot, theta_to, self.robot.home.pose, evaluation=self.evaluation,\n\
    \                        sign_tol=self.tolerance, **options)"
  new: "        return dk_paths(self.robot, theta_to, self.robot.home.pose, evaluation=self.evaluation,\n\
    \                        **options)"
  why: the range problem's batch continuation ignores margins.tolerance
  tests:
  - tests/test_range_any_robot.py::test_the_sign_test_and_verify_use_the_tolerance
- id: min-side-bound-dropped
  issue: '16'
  file: rss6opt/formulations/max_range/spec.py
  old: "np.r_[np.full(6, -ms), self.upper]"
  new: "np.r_[np.zeros(6), self.upper]"
  why: per_chain ignores min_side on the lower bounds (a one-sided box comes back)
  tests:
  - tests/test_range_any_robot.py::test_reachy_per_chain_min_side_moves_both_ways_and_verifies
- id: min-side-infeasible-unreported
  issue: '16'
  file: rss6opt/formulations/max_range/sampled_nlp.py
  old: 'if spec.min_side > 0 and r <= spec.min_side * (1 + 1e-12):'
  new: 'if False:'
  why: a min_side that cannot be met is reported as a generic start-box failure
  tests:
  - tests/test_range_any_robot.py::test_min_side_that_cannot_be_met_says_so
- id: min-side-larger-than-bounds-accepted
  issue: '16'
  file: rss6opt/config/max_range.py
  old: 'if self.min_side > 0 and self.min_side > room.min():'
  new: 'if False:'
  why: a min_side larger than the bounds allow is not bad input
  tests:
  - tests/test_range_any_robot.py::test_bad_bounds_are_one_line_errors
- id: initial-range-not-halved
  issue: '16'
  file: rss6opt/formulations/max_range/sampled_nlp.py
  old: 'if r <= floor * (1 + 1e-12):'
  new: 'if True:'
  why: a start box that is not proper is an error at once instead of being halved
  tests:
  - tests/test_range_any_robot.py::test_initial_range_is_halved_until_the_start_box_is_proper
- id: exchange-unverified-at-max-rounds
  issue: '16'
  file: rss6opt/formulations/range_problem.py
  old: 'if sol.status.success or nlp_ok:'
  new: 'if sol.status.success:'
  why: exchange stopping at max_rounds returns its box unverified
  tests:
  - tests/test_range_any_robot.py::test_exchange_at_max_rounds_verifies_the_box_it_returns
- id: exchange-resolves-after-last-round
  issue: '16'
  file: rss6opt/formulations/max_range/exchange.py
  old: "        if rnd == max_rounds:  # this box was searched; no re-solve that nobody would check\n\
    \            break\n"
  new: ''
  why: exchange re-solves after its last search, returning a box labelled with the previous box's violations
  tests:
  - tests/test_range_any_robot.py::test_exchange_at_max_rounds_verifies_the_box_it_returns
- id: output-dir-not-checked-first
  issue: '16'
  file: rss6opt/pipeline.py
  old: 'check_output_dir(out, '
  new: '(out, '
  why: -o is checked only when the results are written, after the whole solve
  tests:
  - tests/test_range_any_robot.py::test_output_dir_is_checked_before_any_work
- id: output-dir-existing-file-accepted
  issue: '16'
  file: rss6opt/results.py
  old: 'if not path.is_dir():'
  new: 'if False:'
  why: -o naming an existing file is accepted
  tests:
  - tests/test_range_any_robot.py::test_output_dir_is_checked_before_any_work
- id: output-dir-missing-parent-accepted
  issue: '16'
  file: rss6opt/results.py
  old: 'if not parent.is_dir():'
  new: 'if False:'
  why: -o under a path that cannot be created is accepted
  tests:
  - tests/test_range_any_robot.py::test_output_dir_is_checked_before_any_work
- id: cannot-assemble-gives-home-guess-hint
  issue: '16'
  file: rss6opt/robot.py
  old: "            if len(poses) == 0:\n                raise CannotAssemble("
  new: "            if False:\n                raise CannotAssemble("
  why: a robot with no DK solution at theta = 0 gets the wrong 'set home_guess' hint
  tests:
  - tests/test_range_any_robot.py::test_a_robot_that_cannot_assemble_is_bad_input_naming_the_robot_file
- id: cannot-assemble-inline-robot-unnamed
  issue: '16'
  file: rss6opt/pipeline.py
  old: 'if src and getattr(problem.robot, "_source", None) is None:  # an inline robot'
  new: 'if False:'
  why: cannot-assemble of an inline robot does not name the problem file
  tests:
  - tests/test_range_any_robot.py::test_a_robot_that_cannot_assemble_is_bad_input_naming_the_robot_file
- id: reference-always-compared
  issue: '16'
  file: rss6opt/formulations/range_problem.py
  old: 'if cfg.reference is not None:'
  new: 'if True:'
  why: every robot's result is compared with a reference it did not ask for
  tests:
  - tests/test_range_any_robot.py::test_reachy_per_chain_min_side_moves_both_ways_and_verifies
- id: workspace-ignores-motor-limits
  issue: '16'
  file: rss6opt/formulations/workspace/margins.py
  old: 'if motor_limits is not None and limited(np.asarray(motor_limits, float)):'
  new: 'if False:'
  why: the workspace ignores the robot's motor limits
  tests:
  - tests/test_range_any_robot.py::test_workspace_defaults_to_the_motor_limits
- id: theta0-span-fits-always-false
  issue: '16'
  file: rss6opt/formulations/theta0_problem.py
  old: '"span_fits": need <= have + 1e-12,'
  new: '"span_fits": need <= 0,'
  why: the theta0 report says the span never fits the motor travel
  tests:
  - tests/test_range_any_robot.py::test_theta0_reports_whether_the_required_span_fits_the_motor_limits
- id: check-box-no-adaptive-retry
  issue: '16'
  file: rss6opt/formulations/max_range/spec.py
  old: "        for k in np.flatnonzero(~ok):\n            path = spec.path(thetas[k])"
  new: "        for k in np.flatnonzero(~ok)[:0]:\n            path = spec.path(thetas[k])"
  why: the box check gives up on failed lockstep paths without an adaptive retry (conservative next to
    folds)
  tests:
  - tests/test_reachy_mini_range.py::test_common_range_golden_bound_by_det_j2_and_equal_to_a_bisection
- id: ipopt-bound-relaxation-back
  issue: '16'
  file: rss6opt/formulations/max_range/spec.py
  old: '"bound_relax_factor": 0.0,'
  new: ''
  why: IPOPT relaxes the margin bounds, so a box next to a det J2 fold fails verification
  tests:
  - tests/test_reachy_mini_range.py::test_a_box_at_its_bounds_next_to_the_fold_verifies
- id: shortfall-called-unreachable
  issue: '16'
  file: rss6opt/formulations/max_range/spec.py
  old: shortfall = bool(parts)
  new: shortfall = False
  why: a margin shortfall is reported as points that cannot be reached
  tests:
  - tests/test_range_any_robot.py::test_a_margin_shortfall_is_called_one
  - tests/test_reachy_mini_range.py::test_det_j2_shortfall_is_reported_as_one
- id: start-box-failure-is-bad-input
  issue: '16'
  file: rss6opt/formulations/max_range/sampled_nlp.py
  old: "            raise InfeasibleRange(\n                f\"no proper start box"
  new: "            raise InputError(\n                f\"no proper start box"
  why: a valid problem whose start box cannot be made proper exits 2 (bad input) instead of 1
  tests:
  - tests/test_range_any_robot.py::test_start_box_that_fails_even_tiny_is_a_solve_failure_naming_the_file

# ---------------------------------------------------------------- issue 13: the operator
# Status rules and the tracking DK in C (operator.c.j2: each C mutant recompiles the robots)
# and in Python, the trajectory crossing test, velocities, range attachment and clamping.

- id: operator-c-det-threshold
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "out->singular = !(out->det_margin >= lim->det_margin);"
  new: "out->singular = !(out->det_margin >= 0);"
  why: a det J2 margin between 0 and the threshold would pass as ok (C)
  tests: [tests/test_operator.py::test_near_singularity_threshold_is_the_det_margin]

- id: operator-c-j1-threshold
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "if (!(out->j1_margin[i] >= lim->j1_margin)) out->bifurcation |= 1 << i;"
  new: "if (!(out->j1_margin[i] >= 0)) out->bifurcation |= 1 << i;"
  why: a chain at its bifurcation (J1 margin below the threshold) would pass as ok (C)
  tests: [tests/test_operator.py::test_near_singularity_at_a_bifurcation_names_the_chain]

- id: operator-c-reachability-slack
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "if (!(fabs(c[i]) <= 1)) out->unreachable |= 1 << i;"
  new: "if (!(fabs(c[i]) <= 1.5)) out->unreachable |= 1 << i;"
  why: poses with 1 < |c_i| <= 1.5 would not be unreachable (C)
  tests: [tests/test_operator.py::test_unreachable_pose]

- id: operator-c-motor-upper-limit-dropped
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "if (!(lim->motor_min[i] <= theta[i] && theta[i] <= lim->motor_max[i])) out->motor |= 1 << i;"
  new: "if (!(lim->motor_min[i] <= theta[i])) out->motor |= 1 << i;"
  why: an angle above its motor limit would pass (C)
  tests: [tests/test_operator.py::test_outside_motor_limits_on_reachy]

- id: operator-c-motor-lower-limit-dropped
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "if (!(lim->motor_min[i] <= theta[i] && theta[i] <= lim->motor_max[i])) out->motor |= 1 << i;"
  new: "if (!(theta[i] <= lim->motor_max[i])) out->motor |= 1 << i;"
  why: an angle below its motor limit would pass (C)
  tests: [tests/test_operator.py::test_outside_motor_limits_on_reachy]

- id: operator-c-range-lower-bound-dropped
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "if (!(lo >= 0 && hi >= 0)) out->range |= 1 << i;"
  new: "if (!(hi >= 0)) out->range |= 1 << i;"
  why: an angle below the proper range would pass (C)
  tests: [tests/test_operator.py::test_outside_proper_range_paper]

- id: operator-c-precedence-swapped
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "  } else if (out->motor) {\n    out->status = {{ P }}STATUS_OUTSIDE_MOTOR_LIMITS;\n    out->chains = out->motor;\n  } else if (near) {\n    out->status = {{ P }}STATUS_NEAR_SINGULARITY;\n    out->chains = out->bifurcation;"
  new: "  } else if (near) {\n    out->status = {{ P }}STATUS_NEAR_SINGULARITY;\n    out->chains = out->bifurcation;\n  } else if (out->motor) {\n    out->status = {{ P }}STATUS_OUTSIDE_MOTOR_LIMITS;\n    out->chains = out->motor;"
  why: near_singularity would outrank outside_motor_limits (C)
  tests: [tests/test_operator.py::test_precedence_with_several_conditions]

- id: operator-c-tracker-ignores-det-sign
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "    if (bif || !({{ P }}op_assembly_mode * det > 0)) {"
  new: "    if (bif) {"
  why: the tracking DK would cross a parallel singularity into the other assembly mode (C)
  tests: [tests/test_operator.py::test_tracker_stops_at_the_singular_corner_and_recovers]

- id: operator-c-tracker-ignores-j1-sign
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "      if (!({{ P }}op_working_mode[i] * j1s[i] > 0)) bif |= 1 << i;"
  new: "      (void)j1s;"
  why: the tracking DK would cross a bifurcation (C)
  tests: [tests/test_operator.py::test_tracker_reports_the_bifurcating_chain]

- id: operator-c-tracker-ignores-jumps
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "    } else if (!(corr <= tr->jump_ratio * pred + {{ cont_jump_slack }})) {"
  new: "    } else if (0) {"
  why: the tracking DK would accept a corrector that lands on another branch (C)
  tests: [tests/test_operator.py::test_tracker_refuses_jumps_and_bad_input_and_keeps_its_state]

- id: operator-c-tracker-ignores-convergence
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "    } else if (!(r <= tr->tol_mm) || !{{ P }}op_finite(tc, 3) || !{{ P }}op_finite(Rc, 9)) {"
  new: "    } else if (0) {"
  why: the tracking DK would accept a corrector that did not converge (C)
  tests: [tests/test_operator.py::test_check_theta_marches_from_home_like_dk_path]

- id: operator-c-march-failure-not-unreachable
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "  if (out->unreachable || out->track == {{ P }}TRACK_NO_CONVERGENCE) {"
  new: "  if (out->unreachable) {"
  why: crank angles with no DK pose on the home branch would not be unreachable (C)
  tests: [tests/test_operator.py::test_check_theta_marches_from_home_like_dk_path]

- id: operator-c-ik-solve-ignores-reachability
  issue: "13"
  file: rss6opt/codegen/templates/operator.c.j2
  old: "    if (!(fabs(cc[i]) <= 1)) bad |= 1 << i;"
  new: "    (void)cc[i];"
  why: the compiled robot.ik would return angles for an unreachable pose
  tests: [tests/test_operator.py::test_compiled_ik_and_dk_equal_the_sx_ones]

- id: operator-py-det-threshold
  issue: "13"
  file: rss6opt/operator/status.py
  old: "out[\"singular\"][rows] |= (~(d >= limits.det_margin)).astype(np.int32)"
  new: "out[\"singular\"][rows] |= (~(d >= 0)).astype(np.int32)"
  why: a det J2 margin between 0 and the threshold would pass as ok (Python path)
  tests: [tests/test_operator.py::test_near_singularity_threshold_is_the_det_margin]

- id: operator-py-precedence-swapped
  issue: "13"
  file: rss6opt/operator/status.py
  old: "        [unreach, motor, near, rng],\n        [CheckStatus.UNREACHABLE, CheckStatus.OUTSIDE_MOTOR_LIMITS, CheckStatus.NEAR_SINGULARITY,"
  new: "        [unreach, near, motor, rng],\n        [CheckStatus.UNREACHABLE, CheckStatus.NEAR_SINGULARITY, CheckStatus.OUTSIDE_MOTOR_LIMITS,"
  why: near_singularity would outrank outside_motor_limits (Python path)
  tests: [tests/test_operator.py::test_precedence_with_several_conditions]

- id: operator-py-march-ignores-det-sign
  issue: "13"
  file: rss6opt/operator/tracking.py
  old: "        sing = ~(am * det > 0)"
  new: "        sing = np.zeros(len(det), bool)"
  why: the Python march would cross a parallel singularity
  tests: [tests/test_operator.py::test_check_theta_marches_from_home_like_dk_path]

- id: operator-py-march-ignores-jumps
  issue: "13"
  file: rss6opt/operator/tracking.py
  old: "        jump = ~(corr <= settings.jump_ratio * pred + CONT_JUMP_SLACK)"
  new: "        jump = np.zeros(len(corr), bool)"
  why: the Python march would accept a jump to another branch
  tests: [tests/test_operator.py::test_check_theta_marches_from_home_like_dk_path]

- id: trajectory-pose-segments-unchecked
  issue: "13"
  file: rss6opt/operator/trajectory.py
  old: "        if chain[\"status\"][worst] <= ends:"
  new: "        if True:"
  why: a pose segment crossing det J2 = 0 between two good samples would pass
  tests: [tests/test_trajectory_check.py::test_good_samples_on_a_segment_that_crosses_a_singularity_are_caught]

- id: trajectory-theta-refusal-accepted
  issue: "13"
  file: rss6opt/operator/trajectory.py
  old: "        if step is not None and step.accepted:"
  new: "        if step is not None:"
  why: a crank-angle segment the tracker refuses would pass
  tests: [tests/test_trajectory_check.py::test_theta_trajectory_into_the_singular_corner]

- id: trajectory-velocity-limit-slack
  issue: "13"
  file: rss6opt/operator/trajectory.py
  old: "        over = np.abs(dot) > lim"
  new: "        over = np.abs(dot) > 10 * lim"
  why: motor speeds up to 10x the limit would pass
  tests: [tests/test_trajectory_check.py::test_a_clean_trajectory_and_its_velocities]

- id: range-of-another-robot-attached
  issue: "13"
  file: rss6opt/robot.py
  old: "            if theirs is not None and theirs != ours:"
  new: "            if False:"
  why: a proper range computed for another robot would be attached
  tests: [tests/test_operator.py::test_limits_and_attached_ranges]

- id: range-not-verified-attached
  issue: "13"
  file: rss6opt/config/proper_range.py
  old: "    if doc.get(\"verified\") not in (True, \"sampled\", \"certified\"):"
  new: "    if False:"
  why: a box that failed verification would be used as the proper range
  tests: [tests/test_operator.py::test_a_result_that_is_not_verified_is_refused]

- id: clamp-cuts-at-the-last-bad-point
  issue: "13"
  file: rss6opt/operator/checks.py
  old: "    bad = int(np.argmax(~scan.ok))  # the target is not ok, so there is one"
  new: "    bad = len(s) - 1"
  why: clamping would pass the first non-ok pose of a segment that leaves and re-enters
  tests: [tests/test_operator.py::test_clamp_stops_before_the_first_non_ok_pose]

- id: range-thresholds-ignore-tolerance
  issue: "13"
  file: rss6opt/robot.py
  old: "                j1, det = rng.j1_margin - rng.tolerance, rng.det_margin - rng.tolerance"
  new: "                j1, det = rng.j1_margin, rng.det_margin"
  why: the near-singularity thresholds would not allow the verification tolerance (a verified corner reads near_singularity)
  tests: [tests/test_operator.py::test_limits_and_attached_ranges]
# ---------------------------------------------------------------- issue 14: the reduced NLP
- id: reduced-track-accepts-jumps
  issue: '14'
  file: rss6opt/formulations/max_range/implicit.py
  old: "                & (corr <= self.jump_ratio * pred + 1e-7)\n"
  new: "                & (corr >= 0)\n"
  why: a track step whose corrector travels far from the predictor (towards another root) is kept
  tests: [tests/test_range_reduced.py::test_track_step_refuses_jumps_and_sign_changes]
- id: reduced-track-ignores-signs
  issue: '14'
  file: rss6opt/formulations/max_range/implicit.py
  old: "                & np.all(m > -self.sign_tol, axis=1))"
  new: "                & np.all(m > -1e9, axis=1))"
  why: a sample tracked across a bifurcation or into the other assembly mode keeps that root
  tests:
  - tests/test_range_reduced.py::test_tracker_never_adopts_another_assembly_mode
  - tests/test_range_reduced.py::test_track_step_refuses_jumps_and_sign_changes
- id: reduced-no-fallback-from-home
  issue: '14'
  file: rss6opt/formulations/max_range/implicit.py
  old: "            if not ok.all():"
  new: "            if False:"
  why: a sample that the tracker loses is never re-reached from home (its stale root stays)
  tests: [tests/test_range_reduced.py::test_tracker_never_adopts_another_assembly_mode]
- id: reduced-backoff-constant
  issue: '14'
  file: rss6opt/formulations/max_range/implicit.py
  old: '    lin = np.einsum("nji,ni->nj", G, dtheta)'
  new: '    lin = 0 * np.einsum("nji,ni->nj", G, dtheta)'
  why: a sample beyond a singularity reports its stop-point margins, not falling ones
  tests: [tests/test_range_reduced.py::test_a_box_beyond_r_star_is_never_feasible]
- id: reduced-backoff-uncapped
  issue: '14'
  file: rss6opt/formulations/max_range/implicit.py
  old: "    use = cap < vals[rows, j]"
  new: "    use = cap < vals[rows, j] - 1e9"
  why: the straight line from a stop point short of a fold can look feasible beyond the fold
  tests: [tests/test_range_reduced.py::test_backoff_never_feasible_beyond_the_stop_point]
- id: reduced-ift-sign
  issue: '14'
  file: rss6opt/formulations/max_range/implicit.py
  old: "        S = -ca.solve(Fx, Ft)"
  new: "        S = ca.solve(Fx, Ft)"
  why: dx/dtheta of the implicit-function theorem with the wrong sign
  tests:
  - tests/test_range_reduced.py::test_ift_sensitivities_match_central_differences_of_an_independent_dk
- id: reduced-working-set-adds-nothing
  issue: '14'
  file: rss6opt/formulations/max_range/reduced.py
  old: "        viol = np.flatnonzero(outside & (slack < -tolerance))"
  new: "        viol = np.flatnonzero(outside & (slack < -1e9))"
  why: samples outside the working set that violate their margins are never added
  tests: [tests/test_range_reduced.py::test_working_set_and_all_samples_give_the_same_box]
- id: reduced-trusts-ipopt-on-its-samples
  issue: '14'
  file: rss6opt/formulations/max_range/reduced.py
  old: "            converged = short_inside <= tolerance"
  new: "            converged = True"
  why: a box short of the working set's own margins would be returned as solved
  tests: [tests/test_range_reduced.py::test_ipopt_answer_short_of_its_own_samples_is_not_converged]
- id: reduced-chain-rule-lower-bounds
  issue: '14'
  file: rss6opt/formulations/max_range/reduced.py
  old: "(2 * U - 1) if spec.common else np.concatenate([1 - U, U], axis=1)"
  new: "(2 * U - 1) if spec.common else np.concatenate([U, U], axis=1)"
  why: dtheta_k/dtheta_min = diag(1 - u_k) replaced by diag(u_k)
  tests: [tests/test_range_reduced.py::test_nlp_jacobian_chain_rule_through_u_matches_finite_differences]
- id: reduced-det-not-squared
  issue: '14'
  file: rss6opt/formulations/max_range/implicit.py
  old: "jump_ratio: float = 0.5, square_det: bool = True):"
  new: "jump_ratio: float = 0.5, square_det: bool = False):"
  why: the det J2 margin enters the NLP with its unbounded slope at a fold (Reachy Mini per chain)
  tests: [tests/test_range_reduced.py::test_reachy_mini_per_chain_converges_with_det_j2_squared]
- id: reduced-hessian-without-outer-term
  issue: '14'
  file: rss6opt/formulations/max_range/implicit.py
  old: "            H[on] = h.transpose(0, 2, 1) + outer"
  new: "            H[on] = h.transpose(0, 2, 1)"
  why: the Hessian of d|d|/s loses its 2 sign(d) grad d grad d^T / s term
  tests: [tests/test_range_reduced.py::test_nlp_hessian_matches_differences_of_its_jacobian]

# ---------------------------------------------------------------- issue 17: the range certificate
- id: cert-inclusion-without-positive-radius
  issue: "17"
  file: rss6opt/intervals/krawczyk.py
  old: "    inside = (up(bhi + Au) < u) & (down(blo - Au) > -u) & (u <= uU) & (u > 0)"
  new: "    inside = (up(bhi + Au) < u) & (down(blo - Au) > -u) & (u <= uU)"
  why: a negative Krawczyk radius (rho(|A|) >= 1) would pass the inclusion
  tests: [tests/test_certificate.py::test_inclusion_fails_where_there_is_no_solution]
- id: cert-inclusion-without-delta-in-delta-u
  issue: "17"
  file: rss6opt/intervals/krawczyk.py
  old: "    inside = (up(bhi + Au) < u) & (down(blo - Au) > -u) & (u <= uU) & (u > 0)"
  new: "    inside = (up(bhi + Au) < u) & (down(blo - Au) > -u) & (u > 0)"
  why: the Jacobian enclosure would not cover the tube the inclusion is about
  tests: [tests/test_certificate.py::test_inclusion_fails_where_there_is_no_solution]
- id: cert-inclusion-without-a-delta
  issue: "17"
  file: rss6opt/intervals/krawczyk.py
  old: "    Au = nonneg_matvec_up(Amag, u)\n    inside"
  new: "    Au = 0 * u\n    inside"
  why: the Krawczyk image would ignore (I - C J) Delta, so no contraction is proved
  tests: [tests/test_certificate.py::test_inclusion_test_is_the_krawczyk_condition]
- id: cert-residual-bound-too-small
  issue: "17"
  file: rss6opt/intervals/krawczyk.py
  old: "        blo, bhi = down(-nhi - ext), up(-nlo + ext)"
  new: "        blo, bhi = 0.7 * down(-nhi - ext), 0.7 * up(-nlo + ext)"
  why: the enclosure of the affine model's residual would be too small (the solution leaves the tube)
  tests: [tests/test_certificate.py::test_solution_lies_in_the_proved_tube_exactly]
- id: cert-jacobian-without-second-order
  issue: "17"
  file: rss6opt/intervals/krawczyk.py
  old: "        J0lo, J0hi = J0lo.reshape(N, n, n), J0hi.reshape(N, n, n)"
  new: "        J0lo, J0hi = J0lo.reshape(N, n, n), J0hi.reshape(N, n, n)\n        HJlo, HJhi = 0 * HJlo, 0 * HJhi"
  why: the Jacobian enclosure would drop its second-order Taylor terms
  tests: [tests/test_certificate.py::test_solution_lies_in_the_proved_tube_exactly]
- id: cert-margin-without-tube-remainder
  issue: "17"
  file: rss6opt/intervals/krawczyk.py
  old: "        rem = nonneg_matvec_up(mag(mxlo, mxhi), u)"
  new: "        rem = 0 * u[:, :q]"
  why: the J1 margin bound would ignore how far the true pose is from the model (|m_x| u)
  tests: [tests/test_certificate.py::test_krawczyk_enclosures_contain_the_robot_solution]
- id: cert-margin-without-mean-value-term
  issue: "17"
  file: rss6opt/intervals/krawczyk.py
  old: "        margin_lo = down(add(vlo, vlo, glo, glo)[0] - rem)"
  new: "        margin_lo = down(vlo - rem)"
  why: the J1 margin bound would be the value at one point of the leaf only
  tests: [tests/test_certificate.py::test_krawczyk_enclosures_contain_the_robot_solution]
- id: cert-leaf-without-margin-test
  issue: "17"
  file: rss6opt/formulations/certificate.py
  old: "        ok = L.inclusion & np.all(margin_lo >= self.required, axis=1)"
  new: "        ok = L.inclusion"
  why: leaves whose margins are below the requirement would be certified
  tests: [tests/test_certificate.py::test_margin_test_rejects_a_box_below_the_required_margins]
- id: cert-det-without-cos-pitch
  issue: "17"
  file: rss6opt/formulations/certificate.py
  old: "        out = down(dlo / self.Lc3)"
  new: "        out = down(dlo * clo / self.Lc3)"
  why: det J2 = det F_p / cos(pitch) would be computed wrongly
  tests: [tests/test_certificate.py::test_point_leaves_are_tight]
- id: cert-glue-one-side
  issue: "17"
  file: rss6opt/formulations/certificate.py
  old: "            for side in (k, j):"
  new: "            for side in (k,):"
  why: a leaf proved on another branch would be glued to its neighbour
  tests: [tests/test_certificate.py::test_glue_catches_a_leaf_on_another_branch]
- id: cert-home-not-checked
  issue: "17"
  file: rss6opt/formulations/certificate.py
  old: "            inside = bool(np.all((zlo >= ilo) & (zhi <= ihi)))"
  new: "            inside = True"
  why: the certified branch need not pass through the home pose
  tests: [tests/test_certificate.py::test_home_check_catches_a_home_leaf_on_another_branch]
- id: cert-tiling-not-checked
  issue: "17"
  file: rss6opt/formulations/certificate.py
  old: "    return all(complete(p) for p in by_cell.values())"
  new: "    return True"
  why: leaves with gaps or overlaps would be accepted as a tiling of the box
  tests: [tests/test_certificate.py::test_tiling_check_catches_gaps_and_overlaps]
- id: cert-arb-recheck-inclusion-ignored
  issue: "17"
  file: rss6opt/intervals/krawczyk_arb.py
  old: "        inclusion = all((K[i] < uu[i]) and (K[i] > -uu[i]) for i in range(n))"
  new: "        inclusion = True"
  why: the independent arb re-check would agree with any leaf
  tests: [tests/test_certificate.py::test_arb_recheck_agrees_and_catches_weakened_leaves]
- id: interval-mul-not-widened
  issue: "17"
  file: rss6opt/intervals/ops.py
  old: "    return x + (np.abs(x) * _EPS + _TINY)"
  new: "    return x"
  why: rounding would not be outward, so enclosures could miss the exact value
  tests: [tests/test_intervals.py::test_outward_rounding_really_widens]
- id: interval-transcendental-not-widened
  issue: "17"
  file: rss6opt/intervals/ops.py
  old: "    return (down(lo - ulps * np.spacing(np.abs(lo))), up(hi + ulps * np.spacing(np.abs(hi))))"
  new: "    return lo, hi"
  why: "sin/cos/atan2/acos results would not cover libm's error (the size of the 16-ulp margin
    itself cannot be tested here: this machine's errors stay below one ulp on the arguments tried)"
  tests: [tests/test_intervals.py::test_points_contain_arb_ball]
- id: codegen-output-dir-unchecked
  issue: '11'
  file: rss6opt/results.py
  old: "    if problem:\n        raise error("
  new: "    if False:\n        raise error("
  why: codegen and export write into an -o that is a file or under a file without saying so
  tests:
  - tests/test_codegen.py::test_codegen_output_dir_is_bad_input
  - tests/test_export.py
- id: atomic-write-owner-only
  issue: '17'
  file: rss6opt/results.py
  old: "        os.fchmod(fd, 0o666 & ~_umask())"
  new: "        pass"
  why: results, exports and generated C are left owner-only (mkstemp's 0600)
  tests:
  - tests/test_cli.py::test_written_files_get_the_usual_permissions
- id: compiled-without-cffi-silent
  issue: '13'
  file: rss6opt/fastcall.py
  old: "        if backend == \"compiled\":\n            raise CodegenError(\"the compiled per-call path needs cffi"
  new: "        if False:\n            raise CodegenError(\"the compiled per-call path needs cffi"
  why: fast backend 'compiled' without cffi silently runs the SX Functions
  tests:
  - tests/test_operator.py::test_without_cffi_the_sx_path_says_why
- id: theta0-reference-grid-always-equal
  issue: '16'
  file: rss6opt/formulations/theta0_problem.py
  old: '"coarse_grid_equals_reference": bool(np.allclose('
  new: '"coarse_grid_equals_reference": True or bool(np.allclose('
  why: the theta0 report says the reference's coarse grid reproduces it even when it does not
  tests:
  - tests/test_theta0.py::test_reference_comparison_solves_the_reference_grid_too
- id: export-ignores-model-section
  issue: '15'
  file: rss6opt/export/model.py
  old: "        if cfg is None:\n            return cls()"
  new: "        if True:\n            return cls()"
  why: the robot file's model radii and density are ignored by the export
  tests:
  - tests/test_export.py::test_model_section_of_the_robot_file_sets_radii_and_density
- id: robot-file-range-ignored
  issue: '13'
  file: rss6opt/robot.py
  old: "        if cfg.proper_range is not None:\n            robot._attach_file_range(cfg)"
  new: "        if False:\n            robot._attach_file_range(cfg)"
  why: a robot file's proper_range is silently ignored, so checks and codegen run without it
  tests:
  - tests/test_operator.py::test_robot_file_proper_range_is_attached_on_load
- id: robot-file-range-path-not-relative
  issue: '13'
  file: rss6opt/robot.py
  old: "            path = Path(src).parent / path"
  new: "            path = path"
  why: a robot file's proper_range path is read relative to the working directory
  tests:
  - tests/test_operator.py::test_robot_file_proper_range_is_attached_on_load
- id: dk-paths-start-mode-unchecked
  issue: "12 audit"
  file: rss6opt/formulations/direct_kinematics/continuation.py
  old: "    if not _in_mode(j1s0, det0, wm, am):   # as dk_path: nothing is marched"
  new: "    if False:"
  why: dk_paths marches from a start outside the requested modes without saying so
  tests:
  - tests/test_dk.py::test_dk_path_refuses_a_start_outside_the_requested_mode
- id: sweep-key-counts-unused-fields
  issue: '16'
  file: rss6opt/formulations/sweep.py
  old: "        return {k: _given(v) for k, v in obj.items() if v is not None}"
  new: "        return {k: _given(v) for k, v in obj.items()}"
  why: every new optional schema field would invalidate every committed sweep point
  tests:
  - tests/test_sweep.py::test_point_key_changes_with_the_answer_not_with_unused_optional_fields
- id: third-order-drops-cubic-term
  issue: '17'
  file: rss6opt/intervals/krawczyk.py
  old: "        nlo, nhi = add(nlo, nhi, s3lo, s3hi)"
  new: "        nlo, nhi = nlo, nhi"
  why: the third-order form of b would omit its Lagrange remainder (the tube misses the solution)
  tests:
  - tests/test_certificate.py::test_third_order_form_is_tight_and_contains_the_solution
- id: third-order-triple-weights
  issue: '17'
  file: rss6opt/intervals/krawczyk.py
  old: "w = np.array([float(len(set(itertools.permutations(t)))) for t in self.triples])"
  new: "w = np.array([1.0 for t in self.triples])"
  why: the symmetric third-order sum over triples j <= l <= k would count each mixed term once, not 3 or 6 times
  tests:
  - tests/test_certificate.py::test_third_order_form_is_tight_and_contains_the_solution
- id: third-order-sixth
  issue: '17'
  file: rss6opt/intervals/krawczyk.py
  old: "s3lo, s3hi = div(s3lo, s3hi, 6.0, 6.0)"
  new: "s3lo, s3hi = div(s3lo, s3hi, 12.0, 12.0)"
  why: the third-order remainder would be halved
  tests:
  - tests/test_certificate.py::test_third_order_form_is_tight_and_contains_the_solution
- id: third-order-hessian-off-centre
  issue: '17'
  file: rss6opt/intervals/krawczyk.py
  old: "(H2lo, H2hi), = self.hess_centre(*args, c[k], zero_d)"
  new: "(H2lo, H2hi), = self.hess_centre(*args, lo[k], zero_d)"
  why: the second-order coefficient of the third-order form would be taken at a corner, not the centre
  tests:
  - tests/test_certificate.py::test_third_order_form_is_tight_and_contains_the_solution
- id: third-order-union-not-intersection
  issue: '17'
  file: rss6opt/intervals/krawczyk.py
  old: "blo[k], bhi[k] = np.maximum(blo[k], b3lo), np.minimum(bhi[k], b3hi)"
  new: "blo[k], bhi[k] = np.minimum(blo[k], b3lo), np.maximum(bhi[k], b3hi)"
  why: the third-order enclosure would never tighten b (sound, but the form is computed for nothing)
  tests:
  - tests/test_certificate.py::test_third_order_form_is_tight_and_contains_the_solution
- id: third-order-never-on-failed-leaves
  issue: '17'
  file: rss6opt/intervals/krawczyk.py
  old: '"failed": np.flatnonzero(~inclusion & good),'
  new: '"failed": idx[:0],'
  why: the default mode would never retry a failed leaf with the third-order form
  tests:
  - tests/test_certificate.py::test_third_order_only_where_the_second_order_fails
- id: arb-third-order-sixth
  issue: '17'
  file: rss6opt/intervals/krawczyk_arb.py
  old: "        s = s + s3 / 6"
  new: "        s = s + s3 / 12"
  why: the arb re-check's third-order remainder would be halved and pass a tube thinner than the deviation
  tests:
  - tests/test_certificate.py::test_arb_recheck_uses_the_third_order_form_soundly
- id: arb-third-order-unused
  issue: '17'
  file: rss6opt/intervals/krawczyk_arb.py
  old: "b = np.array([b[i].intersection(b3[i]) for b3 in [self._b3("
  new: "b = np.array([b[i].union(b[i]) for b3 in [self._b3("
  why: the arb re-check would ignore the third-order form and disagree with leaves proved by it
  tests:
  - tests/test_certificate.py::test_arb_recheck_uses_the_third_order_form_soundly
- id: third-order-rest-drops-cubic
  issue: '17'
  file: rss6opt/intervals/krawczyk.py
  old: "        fmag = up(f1[k] + 0.5 * mag(*f2) + mag(*f3))"
  new: "        fmag = up(f1[k] + 0.5 * mag(*f2))"
  why: the bound of |Phi| in the rest sum_j T_j C_j Phi would omit its third-order remainder
  tests:
  - tests/test_certificate.py::test_third_order_rest_of_the_affine_preconditioner
- id: arb-third-order-rest-drops-cubic
  issue: '17'
  file: rss6opt/intervals/krawczyk_arb.py
  old: "ext3 = Cj_mag @ (_mag(F0) + _mag(P0 @ T) + _mag(f2) / 2 + _mag(f3))"
  new: "ext3 = Cj_mag @ (_mag(F0) + _mag(P0 @ T) + _mag(f2) / 2)"
  why: the arb re-check's bound of the rest sum_j T_j C_j Phi would omit the third-order remainder
  tests:
  - tests/test_certificate.py::test_arb_recheck_uses_the_third_order_form_soundly
- id: certificate-initial-h-ignores-probes
  issue: '17'
  file: rss6opt/formulations/certificate_problem.py
  old: "            if rate >= pass_rate:\n                return h, tried"
  new: "            if True:\n                return h, tried"
  why: initial_h auto would keep 0.2 rad cells on a robot whose DK needs 0.045 (Reachy Mini), wasting the CPU budget on failing cells
  tests:
  - tests/test_certificate.py::test_initial_h_auto_measures_the_leaf_size_each_robot_needs
- id: sweep-keeps-base-proper-range
  issue: '13'
  file: rss6opt/formulations/sweep.py
  old: '    data.pop("proper_range", None)'
  new: '    pass'
  why: every design point of a sweep over a robot file with a proper_range fails on the range's parameter hash
  tests:
  - tests/test_operator.py::test_robot_file_proper_range_stays_with_that_robot
- id: result-robot-keeps-proper-range
  issue: '13'
  file: rss6opt/robot.py
  old: '        data = {k: v for k, v in data.items() if k != "proper_range"}'
  new: '        pass'
  why: certify on a result whose robot file had a relative proper_range fails to find it
  tests:
  - tests/test_operator.py::test_robot_file_proper_range_stays_with_that_robot
