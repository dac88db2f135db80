"""Mutation check: plant one known bug at a time and see whether the test suite catches it.

Each mutation is a literal text replacement in one or more package files (each ``old`` text must
occur exactly once, so a refactor that moves the code makes the script fail loudly rather than
silently plant nothing). The tracked files are copied once to a scratch folder; for each mutation
the file is patched there, the suite runs against the copy (``PYTHONPATH`` points at it, so test
subprocesses import the mutant too) and stops at the first failure (``-x``: caught is caught),
and the file is restored. A run without any mutation comes first and must pass.

    python bench/mutation_check.py                 # all mutations, table on stdout
    python bench/mutation_check.py --only occlusion_disabled,fov_mask_removed
    python bench/mutation_check.py --list

Not part of CI (about 10-20 minutes on 2 cores). Its table goes in docs/testing.md.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutation:
    name: str
    what: str
    edits: tuple[tuple[str, str, str], ...]  # (file, old text, new text)


MUTATIONS = (
    Mutation(
        "lights_filter_removed",
        "a dark target face still transmits (plugin's lights filter skipped)",
        (("vvlp_sumo/cosim/plugin.py", "            if not lit.all():", "            if False:"),),
    ),
    Mutation(
        "relation_filter_drops_pairs",
        "a run evaluating its relations only skips the face pairs of every other relation's vehicles",
        (
            (
                "vvlp_sumo/cosim/relation_rows.py",
                "        return self._keys >> 32, self._keys & 0xFFFFFFFF\n",
                "        return self._keys[::2] >> 32, self._keys[::2] & 0xFFFFFFFF\n",
            ),
        ),
    ),
    Mutation(
        "relation_filter_at_every_fidelity",
        "a run evaluates its relations only also where other instants' pairs feed its results (analytic)",
        (
            (
                "vvlp_sumo/cosim/runner.py",
                "        return self.clock.last_only and (self.clock.sample_interval_s or step_s)",
                "        return True or (self.clock.sample_interval_s or step_s)",
            ),
        ),
    ),
    Mutation(
        "warm_up_in_this_process",
        "the warm-up runs libsumo in the worker's own process (its route handler's draws counted on)",
        (
            (
                "vvlp_sumo/cosim/warm_start.py",
                "        sys.stdout.flush()\n",
                '        sys.argv = ["w", *args, repr(float(begin_s)), str(partial)]\n        exec(_WARM_UP, {})\n',
            ),
            (
                "vvlp_sumo/cosim/warm_start.py",
                '[sys.executable, "-c", _WARM_UP, *args, repr(float(begin_s)), str(partial)]',
                '[sys.executable, "-c", "pass"]',
            ),
        ),
    ),
    Mutation(
        "workers_serve_several_runs",
        "a study's local workers run one run after another in the same process",
        (
            (
                "vvlp_sumo/study/executors.py",
                "    queue = [(spec, 0) for spec in specs]  # (run, attempts before)\n",
                "    queue = [(spec, 0) for spec in specs]\n    shared = ProcessPoolExecutor(processes, mp_context=ctx)\n",  # noqa: E501
            ),
            (
                "vvlp_sumo/study/executors.py",
                "                pool = ProcessPoolExecutor(1, mp_context=ctx,",
                "                pool = shared or ProcessPoolExecutor(1, mp_context=ctx,",
            ),
            ("vvlp_sumo/study/executors.py", "                pool.shutdown(wait=True)  #", "                pass  #"),
        ),
    ),
    Mutation(
        "forked_workers_watch_their_parent_only",
        "a study's forked workers watch only their parent (the forkserver, which outlives a killed driver)",
        (
            (
                "vvlp_sumo/study/executors.py",
                "        while os.getppid() == parent and _alive(driver_pid):",
                "        while os.getppid() == parent:",
            ),
        ),
    ),
    Mutation(
        "forkserver_left_running",
        "a local study leaves its forkserver running (its workers' CPU time not the study's children's)",
        (
            (
                "vvlp_sumo/study/executors.py",
                "        _end_forkserver(ctx)  # (every worker has ended: else it would wait for them)",
                "        pass",
            ),
        ),
    ),
    Mutation(
        "written_estimates_without_context",
        "estimate rows written to a run's table built as a study's join rows (no SUMO context, truth, errors or names)",
        (
            (
                "vvlp_sumo/cosim/runner.py",
                "        to_table = out is not None and out.sink is None",
                "        to_table = False",
            ),
        ),
    ),
    Mutation(
        "relation_face_pairs_out_of_range",
        "the face pairs of a study's relations keep faces beyond the receivers' range",
        (
            (
                "vvlp_sumo/geometry.py",
                "    keep = np.flatnonzero(_faces_facing(v, units, ei, fe, gi, fg, max_range_m + margin_m))",
                "    keep = np.flatnonzero(_faces_facing(v, units, ei, fe, gi, fg, np.inf))",
            ),
        ),
    ),
    Mutation(
        "far_leaders_kept",
        "SUMO leaders beyond the receivers' range kept as leader relations",
        (
            (
                "vvlp_sumo/cosim/relation_rows.py",
                'near = ctx["leader_gap_m"][idx] <= cfg.qrx.max_range_m',
                'near = ctx["leader_gap_m"][idx] <= np.inf',
            ),
        ),
    ),
    Mutation(
        "cm_level_without_mobility",
        "the cm-level criterion ignores the mobility-induced error",
        (
            (
                "vvlp_sumo/study/availability.py",
                'predicted = np.asarray(estimates["sqrt_crlb_m"]) + np.asarray(estimates["mobility_error_m"])',
                'predicted = np.asarray(estimates["sqrt_crlb_m"]) + 0 * np.asarray(estimates["mobility_error_m"])',
            ),
        ),
    ),
    Mutation(
        "mobility_lag_without_period",
        "mobility lag without the following period (T_w / 2 only)",
        (
            (
                "vvlp_sumo/pair_stage.py",
                "return float(error_reference_s(cfg, 0.0)) + cfg.timing.period_s() - float(window_middle_s(cfg, 0.0))",
                "return float(error_reference_s(cfg, 0.0)) - float(window_middle_s(cfg, 0.0))",
            ),
        ),
    ),
    Mutation(
        "study_reruns_finished_runs",
        "a re-run study executes its finished runs again",
        (
            (
                "vvlp_sumo/study/driver.py",
                'return meta is not None and meta.get("status") == "complete"',
                "return False",
            ),
        ),
    ),
    Mutation(
        "no_daytime_running_lights",
        "vehicles without lights on by day show no front running lights either",
        (
            (
                "vvlp_sumo/cosim/fleet_reader.py",
                'return (policy.daytime_running_lights == "front", False), False',
                "return (False, False), False",
            ),
        ),
    ),
    Mutation(
        "outage_runs_merged_across_gaps",
        "outages run on across a relation's gaps in time",
        (
            (
                "vvlp_sumo/study/availability.py",
                "contiguous[1:] &= np.abs(t[1:] - t[:-1] - sample_s) < 1e-6",
                "contiguous[1:] &= True",
            ),
        ),
    ),
    Mutation(
        "bearing_sign_flipped",
        "measured bearing sign flipped (QRX imbalance (L - R) / sum)",
        (
            (
                "vvlp_sumo/measure/techniques.py",
                "theta = angle_at((right - left) / (right + left),",
                "theta = angle_at((left - right) / (right + left),",
            ),
        ),
    ),
    Mutation(
        "physics_psd_x2",
        "physics-preset noise PSD x2 (channel.noise_psd_a2_per_hz)",
        (
            (
                "vvlp_sumo/channel.py",
                "    return quadrant_noise_variance_a2(quadrant_power_w, background_a, cfg) / cfg.noise.effe",
                "    return 2 * quadrant_noise_variance_a2(quadrant_power_w, background_a, cfg) / cfg.noise.effe",
            ),
        ),
    ),
    Mutation(
        "per_sample_noise_x2",
        "per-sample noise variance x2, both presets",
        (
            (
                "vvlp_sumo/channel.py",
                "return SURVEY_K_P_A2_PER_W * cfg.noise.signal_shot_scale, k0",
                "return 2 * SURVEY_K_P_A2_PER_W * cfg.noise.signal_shot_scale, 2 * k0",
            ),
            (
                "vvlp_sumo/channel.py",
                "return per_watt * to_sample, floor * to_sample",
                "return 2 * per_watt * to_sample, 2 * floor * to_sample",
            ),
        ),
    ),
    Mutation(
        "incidence_cosine_dropped",
        "incidence cosine dropped from the received power (Eq. 3)",
        (
            (
                "vvlp_sumo/channel.py",
                "source * aperture_m2 * max(y / d, 0.0) / (d * d)",
                "source * aperture_m2 / (d * d)",
            ),
        ),
    ),
    Mutation(
        "occlusion_disabled",
        "occlusion disabled entirely (no link is ever OCCLUDED)",
        (
            (
                "vvlp_sumo/face_pairs.py",
                "    if not blocked.any():\n",
                "    if True:\n",
            ),
        ),
    ),
    Mutation(
        "fov_mask_removed",
        "lens FoV mask removed in the link budget",
        (
            (
                "vvlp_sumo/channel.py",
                "elif code == 0 and not abs(theta[i]) <= lens_fov_rad:",
                "elif False:",
            ),
        ),
    ),
    Mutation(
        "window_length_ignored",
        "configured window length ignored (window = VLP period)",
        (
            (
                "vvlp_sumo/config.py",
                'return self.period_s() if self.window_mode == "period" else self.window_s',
                "return self.period_s()",
            ),
        ),
    ),
    Mutation(
        "weather_attenuation_dropped",
        "weather attenuation dropped from the link budget",
        (
            (
                "vvlp_sumo/channel.py",
                "p = p * attenuation_at(d, attenuation_db_per_m)",
                "p = p",
            ),
        ),
    ),
    Mutation(
        "lambertian_order_plus_one",
        "TX pattern order wrong: cos^(m+1) in the Lambertian",
        (("vvlp_sumo/optics/tx_patterns.py", "cos_phi**self.order", "cos_phi ** (self.order + 1.0)"),),
    ),
    Mutation(
        "lambertian_order_truncated",
        "TX pattern order wrong: physics preset truncates m (11 for 20 deg)",
        (
            (
                "vvlp_sumo/optics/tx_patterns.py",
                "np.radians(tx_cfg.half_power_angle_deg), tx_cfg.lambertian_order_rounding)",
                'np.radians(tx_cfg.half_power_angle_deg), "truncate")',
            ),
        ),
    ),
    Mutation(
        "tx_order_swapped",
        "TX order of a face swapped (TX 1 taken as the viewer's right light)",
        (("vvlp_sumo/geometry.py", "TX_ORDER = (1, 0)", "TX_ORDER = (0, 1)"),),
    ),
    Mutation(
        "running_displacement_sign",
        "running-fix displacement sign flipped",
        (
            (
                "vvlp_sumo/positioning/base.py",
                "return self.displacement_m * np.cos(self.displacement_angle_rad), self.displacement_m * np.sin(",
                "return -self.displacement_m * np.cos(self.displacement_angle_rad), -self.displacement_m * np.sin(",
            ),
        ),
    ),
    Mutation(
        "kdtree_reach_no_margin",
        "k-d tree pair search radius without margin (range only)",
        (
            (
                "vvlp_sumo/geometry.py",
                "reach = max_range_m + float(np.max(v.length_m[pos_eq])) + margin_m",
                "reach = max_range_m",
            ),
        ),
    ),
    Mutation(
        "occluder_grid_too_narrow",
        "occluder candidates searched in the cell columns of the strip's box but its last (misses neighbours)",
        (
            (
                "vvlp_sumo/geometry.py",
                "min(int((hi_x - x0) / cell), nx - 1) + 1):",
                "min(int((hi_x - x0) / cell), nx - 1)):",
            ),
        ),
    ),
    Mutation(
        "step_join_one_instant_late",
        "a study run's per-instant join waits for estimates after an instant instead of at it",
        (
            (
                "vvlp_sumo/study/availability.py",
                "ready = [rel for key, rel in self._waiting if key <= self._last_key]\n"
                "        self._waiting = [(key, rel) for key, rel in self._waiting if key > self._last_key]",
                "ready = [rel for key, rel in self._waiting if key < self._last_key]\n"
                "        self._waiting = [(key, rel) for key, rel in self._waiting if key >= self._last_key]",
            ),
        ),
    ),
    Mutation(
        "step_join_names_unsorted",
        "a study run's joined availability keeps each part's category order instead of the run's sorted names",
        (
            (
                "vvlp_sumo/study/availability.py",
                "            frame[c] = _sorted_categorical(frame[c])  # (the whole run's sorted names)",
                "            frame[c] = pd.Categorical(frame[c])",
            ),
        ),
    ),
    Mutation(
        "study_span_from_zero",
        "a study run's simulated span counted from 0 instead of from where its VLP began",
        (
            (
                "vvlp_sumo/study/execute.py",
                "sim_s=run.t_s - run.vlp_begin_s,",
                "sim_s=run.t_s - spec.begin_s,",
            ),
        ),
    ),
    Mutation(
        "study_outages_in_steps_when_sampled_coarser",
        "a study run counts its outages in SUMO steps although it samples every bound_sample_interval_s",
        (
            (
                "vvlp_sumo/study/execute.py",
                'count_tables(join.result(), float(run.outputs.manifest["availability_sample_s"]))',
                'count_tables(join.result(), float(run.outputs.manifest["step_length_s"]))',
            ),
        ),
    ),
    Mutation(
        "coarser_sample_starts_unaligned",
        "a coarser bound sample starts at the first step instead of the first multiple of its interval",
        (
            (
                "vvlp_sumo/cosim/vlp_clock.py",
                "            self._sampled_slot = math.floor(t_s / self.sample_interval_s + 1e-9)",
                "            self._sampled_slot = None",
            ),
        ),
    ),
    Mutation(
        "occluder_room_overflow_dropped",
        "occluder candidates beyond the first pass's room dropped (no counted second pass)",
        (
            (
                "vvlp_sumo/geometry.py",
                "        if count <= room:\n            break",
                "        if True:\n            count = min(count, room)\n            break",
            ),
        ),
    ),
    Mutation(
        "candidates_reverse_faces_unswapped",
        "candidate pairs in the order (j, i) reuse the (i, j) face test without swapping the faces",
        (
            (
                "vvlp_sumo/geometry.py",
                "np.concatenate([keep_ij, keep_ij.transpose(0, 2, 1)])",
                "np.concatenate([keep_ij, keep_ij])",
            ),
        ),
    ),
    Mutation(
        "boresight_cos_sign",
        "Lambertian intensity from cos phi with the boresight's sign flipped",
        (
            (
                "vvlp_sumo/channel.py",
                "boresight_cos[i] = -along / d",
                "boresight_cos[i] = along / d",
            ),
        ),
    ),
    Mutation(
        "context_skipped_with_output",
        "the SUMO context (lanes, leaders) skipped also in runs with output files",
        (
            (
                "vvlp_sumo/cosim/runner.py",
                "context = keep.rows or keep.unseen",
                "context = keep.unseen",
            ),
        ),
    ),
    Mutation(
        "motion_margin_zero",
        "motion margin of the step's pair search zero",
        (
            (
                "vvlp_sumo/cosim/plugin.py",
                "margin_m = 2.0 * float(moved[ok].max(initial=0.0)) + MOTION_SLACK_M",
                "margin_m = 0.0",
            ),
        ),
    ),
    Mutation(
        "bearing_beyond_usable_fov",
        "bearings kept for links beyond the usable FoV (noise pulls a saturated imbalance inside)",
        (
            (
                "vvlp_sumo/measure/techniques.py",
                "b_reason = _first_not_ok(detected, usable, in_table)",
                "b_reason = _first_not_ok(detected, 0, in_table)",
            ),
        ),
    ),
    Mutation(
        "survey_running_range_root_ignored",
        "survey2023's running range fix takes the larger-y root without clipping",
        (
            (
                "vvlp_sumo/positioning/running.py",
                'survey = m.running_range_root == "survey_plus_clipped"',
                "survey = False",
            ),
        ),
    ),
    Mutation(
        "es5_ego_heading_not_rotated",
        "recorded tracks put into the ego frame without the rotation by its heading",
        (
            (
                "vvlp_sumo/relative.py",
                "    normal = face_normals(ego)[:, FRONT]\n",
                "    normal = np.tile([0.0, 1.0], (n, 1))\n",
            ),
        ),
    ),
    Mutation(
        "replay_one_step_late",
        "replay moves vehicles to the pose of the step's start instead of its end",
        (
            (
                "vvlp_sumo/cosim/session.py",
                "self.replay.before_step(api, api.simulation.getTime() + api.simulation.getDeltaT())",
                "self.replay.before_step(api, api.simulation.getTime())",
            ),
        ),
    ),
    Mutation(
        "replay_centre_as_bumper",
        "replay passes the box centre where SUMO expects the front bumper",
        (("vvlp_sumo/cosim/replay.py", 'xf = x + v["half_length"] * math.cos(psi)', "xf = x"),),
    ),
    Mutation(
        "replay_psi_not_unwrapped",
        "replay interpolates psi without unwrapping across +-pi",
        (
            (
                "vvlp_sumo/cosim/replay.py",
                '"psi": np.unwrap(g["psi_rad"].to_numpy(float)),',
                '"psi": g["psi_rad"].to_numpy(float),',
            ),
        ),
    ),
    Mutation(
        "pairs_of_interest_ignored",
        "a replay's pairs file does not restrict the pairs",
        (("vvlp_sumo/cosim/plugin.py", "if self.pair_filter is not None and len(ps.ego):", "if False:"),),
    ),
    Mutation(
        "gui_markers_a_step_behind",
        "sumo-gui markers set after the whole step (drawn with the next step's vehicles)",
        (
            ("vvlp_sumo/cosim/runner.py", "self.session.step(finish=False)", "self.session.step()"),
            ("vvlp_sumo/cosim/gui.py", "        finish_step()\n", "        pass\n"),
        ),
    ),
    Mutation(
        "lanelet_direction_ignored",
        "lanelet centre line kept in point order (driving direction from 'left' ignored)",
        (("interaction_import/lanelet_map.py", "        centre = centre[::-1]  # 'left' lies", "        pass  # "),),
    ),
    Mutation(
        "allocator_mmap_threshold_kept",
        "freed-memory reuse sets only the trim threshold (large arrays still mmapped afresh)",
        (
            (
                "vvlp_sumo/allocator.py",
                "mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)",
                "mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)",
            ),
        ),
    ),
    Mutation(
        "waveform_sums_share_uncorrected",
        "waveform: the quadrants' noise sums not made independent of the summed range noise",
        (
            (
                "vvlp_sumo/measure/lockin.py",
                "noise_c += share * (sd_range[i] * nc - uc_sum)",
                "noise_c += share * sd_range[i] * nc",
            ),
            (
                "vvlp_sumo/measure/lockin.py",
                "noise_s += share * (sd_range[i] * ns - us_sum)",
                "noise_s += share * sd_range[i] * ns",
            ),
        ),
    ),
    Mutation(
        "waveform_equal_noise_shares",
        "waveform: each quadrant takes a quarter of the summed range noise, whatever its variance",
        (("vvlp_sumo/measure/lockin.py", "share = var_q[i, q] / total_var if total_var > 0 else 0.0", "share = 0.25"),),
    ),
    Mutation(
        "waveform_amplitude_ramp_dropped",
        "waveform: the quadrant amplitude held at the window's start (its ramp dropped)",
        (
            (
                "vvlp_sumo/measure/lockin.py",
                "acc_c = amp_a[i, 0, q] * tc + da_q * fc + noise_c",
                "acc_c = amp_a[i, 0, q] * tc + noise_c",
            ),
        ),
    ),
    Mutation(
        "tracker_process_noise_zero",
        "tracker: process noise set to zero (the filter trusts constant velocity)",
        (("vvlp_sumo/positioning/tracking.py", "        self.q = accel_std_m_s2**2", "        self.q = 0.0"),),
    ),
    Mutation(
        "tracker_coast_from_last_fix",
        "tracker: the prediction after a coast runs from the last fix instead of the last state",
        (
            (
                "vvlp_sumo/positioning/tracking.py",
                "dt[live] = t_s[live] - self.t_s[j[live]]",
                "dt[live] = t_s[live] - self.t_fix_s[j[live]]",
            ),
        ),
    ),
    Mutation(
        "run_ignores_seed",
        "`run` ignores --seed",
        (("vvlp_sumo/cli.py", "        seed=args.seed,", "        seed=0,"),),
    ),
    Mutation(
        "resume_after_latest_table",
        "`resume` continues after the latest table's last instant instead of the earliest",
        (
            (
                "vvlp_sumo/cosim/run_outputs.py",
                "last = None if None in lasts else min(lasts)",
                "last = None if None in lasts else max(lasts)",
            ),
        ),
    ),
    Mutation(
        "channel_tx_only_y",
        "`channel --tx x,y,z` keeps only y",
        (
            (
                "vvlp_sumo/cli.py",
                "points = np.array([xyz + [0.0] * (3 - len(xyz))])",
                "points = np.array([[0.0, xyz[1], 0.0]])",
            ),
        ),
    ),
    Mutation(
        "history_pose_nan_at_own_snapshot",
        "pose history: a leaving vehicle's pose at its last snapshot is a + (b - a) 0 = NaN",
        (("vvlp_sumo/cosim/history.py", "out[at_a], out[at_b] = a[at_a], b[at_b]", "pass"),),
    ),
    Mutation(
        "unbounded_fixes_counted",
        "fixes without a finite bound keep reason OK",
        (
            (
                "vvlp_sumo/pair_stage.py",
                "fixes = {name: undetermined_unbounded(fix, bounds[name]) for name, fix in fixes.items()}",
                "pass",
            ),
        ),
    ),
    Mutation(
        "study_workers_orphaned",
        "study workers do not die with their driver (no initializer)",
        (
            (
                "vvlp_sumo/study/executors.py",
                "initializer=start_worker, initargs=start)",
                "initializer=None)",
            ),
        ),
    ),
    Mutation(
        "replay_default_window_not_the_recording",
        "a replay's default window is --begin 0 --duration 20, not the recorded span",
        (
            (
                "vvlp_sumo/cosim/runner.py",
                'return replay.first_s, max(replay.end_s - replay.first_s, 0.0) or None, "recorded"',
                "return 0.0, 20.0, None",
            ),
        ),
    ),
    Mutation(
        "map_coverage_unchecked",
        "tracks off the given map import without an error or warning",
        (("interaction_import/importer.py", "warnings += check_map_covers(tracks.table, lanelets, map_file)", "pass"),),
    ),
    Mutation(
        "unscored_fixes_counted",
        "fixes whose truth at the error reference is unknown keep reason OK",
        (("vvlp_sumo/schema.py", "reason[(reason == Reason.OK) & ~truth_known] = Reason.NO_TRUTH", "pass"),),
    ),
    Mutation(
        "levels_not_separated",
        "links between levels of the road network kept (no deck or tunnel roof between)",
        (
            (
                "vvlp_sumo/cosim/plugin.py",
                "if self.history.has_height:  # a deck or a tunnel roof between two levels of the network",
                "if False:",
            ),
        ),
    ),
    Mutation(
        "network_points_level_ignored",
        "only the lights decide the level, not the vehicles' SUMO positions (a lane steeper than any road kept)",
        (
            (
                "vvlp_sumo/cosim/plugin.py",
                "blocked |= different_levels(dh, v_e.ground_z_m[rg] - v_e.ground_z_m[re]).reshape(k_n, n, 1, 1)",
                "pass",
            ),
        ),
    ),
    Mutation(
        "buildings_ignored",
        "building polygons block no link",
        (
            (
                "vvlp_sumo/cosim/plugin.py",
                "if self.obstacles is not None:  # a building's outline between the two faces",
                "if False:",
            ),
        ),
    ),
    Mutation(
        "building_edges_binned_in_one_column",
        "a wall is binned only in the grid column of its first end (walls spanning cells missed)",
        (
            (
                "vvlp_sumo/obstacles.py",
                "ix1 = int((max(edges[e, 0], edges[e, 2]) - x0) / cell)",
                "ix1 = ix0",
            ),
        ),
    ),
    Mutation(
        "touching_a_wall_passes",
        "a link that ends on a wall is not blocked (strict crossing only)",
        (
            (
                "vvlp_sumo/obstacles.py",
                "return d1 * d2 <= 0.0 and d3 * d4 <= 0.0",
                "return d1 * d2 < 0.0 and d3 * d4 < 0.0",
            ),
        ),
    ),
    Mutation(
        "tunnel_exempts_either_end",
        "buildings block nothing when one end of a link is in a tunnel",
        (
            (
                "vvlp_sumo/cosim/plugin.py",
                "walls[:, underground[vis.ego] & underground[vis.target]] = False",
                "walls[:, underground[vis.ego] | underground[vis.target]] = False",
            ),
        ),
    ),
    Mutation(
        "every_polygon_an_obstacle",
        "polygons of every type block links (a parking lot as a wall)",
        (
            (
                "vvlp_sumo/cosim/network.py",
                'if any(kind == t or kind.startswith(t + ".") for t in wanted):',
                "if True:",
            ),
        ),
    ),
    Mutation(
        "roundabout_class_lost",
        "roundabout edges take their OSM type as road class",
        (("vvlp_sumo/cosim/network.py", "    if in_roundabout:\n", "    if False:\n"),),
    ),
    Mutation(
        "cells_truncated_toward_zero",
        "map cells of negative coordinates truncated toward 0 (two cells merged at the axes)",
        (
            (
                "vvlp_sumo/study/availability.py",
                "x, y = (np.floor(np.asarray(table[c], float) / cell_m) * cell_m for c in",
                "x, y = (np.trunc(np.asarray(table[c], float) / cell_m) * cell_m for c in",
            ),
        ),
    ),
    Mutation(
        "replay_drops_the_last_estimate",
        "a replay stops one estimate early (the survey's 100th ES2 estimate missing)",
        (
            (
                "vvlp_sumo/relative.py",
                "n_est = int(np.floor((traj.duration_s - window) / period + 1e-9)) + 1",
                "n_est = int(np.floor((traj.duration_s - window - period) / period + 1e-9)) + 1",
            ),
        ),
    ),
    Mutation(
        "es5_whole_span_by_default",
        "ES5 replays the pair's whole common span, not the survey's first 1.5 s",
        (("vvlp_sumo/paper/es5.py", "    if end_ms is None:\n        t1 = min(t1, t0 + WINDOW_S)", "    pass"),),
    ),
    Mutation(
        "es5_frame_ignores_the_preset",
        "ES5 converts the pair rigidly under every preset (survey2023's frame conversion lost)",
        (
            (
                "vvlp_sumo/paper/es5.py",
                "start_ms, end_ms, cfg.positioning.recorded_pair_frame)",
                "start_ms, end_ms)",
            ),
        ),
    ),
    Mutation(
        "es6_conditions_ignore_the_preset",
        "ES6/ES7 at clear night under survey2023 too",
        (
            (
                "vvlp_sumo/paper/es6.py",
                'weather, daylight = CONDITIONS.get(cfg.preset, CONDITIONS["physics"])',
                'weather, daylight = CONDITIONS["physics"]',
            ),
        ),
    ),
    Mutation(
        "lockin_threshold_ignored",
        "the survey's 1e-5 V lock-in threshold drops no bearing",
        (
            (
                "vvlp_sumo/measure/techniques.py",
                "if in_table == 0 and (left < min_half_a or right < min_half_a):",
                "if False:",
            ),
        ),
    ),
    Mutation(
        "no_intersection_reported_as_degenerate",
        "trilateration without intersection reported as DEGENERATE_GEOMETRY (not counted apart)",
        (
            (
                "vvlp_sumo/positioning/classical_direct.py",
                "np.isfinite(x) and disc <= 0:\n        reason = _NO_INTERSECTION",
                "np.isfinite(x) and disc <= 0:\n        pass",
            ),
        ),
    ),
    Mutation(
        "gui_imports_the_report",
        "the GUI takes the method colours from the report package again (an upward import)",
        (
            (
                "vvlp_sumo/cosim/gui.py",
                "from ..style import method_colours",
                "from ..report.run_report import method_colours",
            ),
        ),
    ),
    Mutation(
        "core_imports_the_importer",
        "ES5 reads tracks through interaction_import again (the two packages import each other)",
        (
            (
                "vvlp_sumo/paper/es5.py",
                "from ..interaction_tracks import read_tracks",
                "from interaction_import.importer import read_tracks",
            ),
        ),
    ),
    Mutation(
        "run_id_ignores_the_scenarios_files",
        "a study's run id hashes the .sumocfg only, not the network, routes, additionals or state it names",
        (
            (
                "vvlp_sumo/cosim/scenarios.py",
                "for path in scenario_input_files(sumocfg)}",
                "for path in scenario_input_files(sumocfg)[:1]}",
            ),
        ),
    ),
    Mutation(
        "worker_output_on_the_terminal",
        "a study worker's SUMO output reaches the study's terminal (no per-run log)",
        (("vvlp_sumo/study/execute.py", "        with _output_to(log):", "        with contextlib.nullcontext():"),),
    ),
    Mutation(
        "warm_up_not_shared",
        "every run of a study warms SUMO up itself, although the state of its key exists",
        (
            (
                "vvlp_sumo/cosim/warm_start.py",
                "        if path.is_file():\n            return path, False",
                "        if False:\n            pass",
            ),
        ),
    ),
    Mutation(
        "wrapped_interrupt_is_a_failure",
        "a Ctrl-C that numba re-raised as a SystemError ends the run as failed",
        (
            (
                "vvlp_sumo/cosim/runner.py",
                "if exc_type is not None and interrupted(exc):",
                "if exc_type is KeyboardInterrupt:",
            ),
        ),
    ),
    Mutation(
        "occluders_on_every_level",
        "a vehicle on a deck above occludes the links below",
        (
            (
                "vvlp_sumo/geometry.py",
                "keep = same_level(z[occ], 0.5 * (z[e_pos[pair_of]] + z[g_pos[pair_of]]))",
                "keep = np.ones(occ.size, bool)",
            ),
        ),
    ),
    Mutation(
        "rear_face_ignores_slope",
        "the rear lights at the front bumper's height on a grade",
        (
            (
                "vvlp_sumo/geometry.py",
                "drop = 0.0 if v.slope_rad is None else",
                "drop = 0.0 if True else",
            ),
        ),
    ),
    Mutation(
        "teleport_poses_kept",
        "a teleported vehicle's poses before the jump kept (motion interpolated over it)",
        (("vvlp_sumo/cosim/history.py", "        if idx.size == 0 or len(self.snaps) < 2:", "        if True:"),),
    ),
    Mutation(
        "teleport_pair_state_kept",
        "a teleported vehicle's running-fix inputs and tracks kept",
        (("vvlp_sumo/pair_stage.py", "        if vehicles.size == 0:\n            return", "        return"),),
    ),
    Mutation(
        "duration_from_zero",
        "a run of a configuration beginning after 0 counts --duration from 0 (ends at once)",
        (
            (
                "vvlp_sumo/cosim/runner.py",
                "self.t_s >= self.vlp_begin_s + self.duration_s - 1e-9",
                "self.t_s >= self.begin_s + self.duration_s - 1e-9",
            ),
        ),
    ),
    Mutation(
        "single_light_sends_tx2",
        "a motorcycle (one light per face) still sends a TX 2",
        (("vvlp_sumo/cosim/plugin.py", "        if single.any():  # a single-light target", "        if False:  #"),),
    ),
    Mutation(
        "single_light_is_an_ego",
        "a vehicle with one light per face measures as an ego",
        (
            (
                "vvlp_sumo/cosim/plugin.py",
                "keep_masks.append(light_count[ps.ego] == 2)",
                "pass",
            ),
        ),
    ),
    Mutation(
        "parked_vehicles_take_part",
        "parked vehicles keep their lights and receivers by default",
        (
            (
                "vvlp_sumo/cosim/fleet_reader.py",
                'np.flatnonzero(speed_m_s == 0.0) if self.cfg.lights.parked == "off" else',
                "np.flatnonzero(speed_m_s == 0.0) if False else",
            ),
        ),
    ),
    Mutation(
        "no_crossing_relation",
        "crossing traffic at junctions belongs to no relation",
        (
            (
                "vvlp_sumo/relations.py",
                "elif cross_lo_rad <= turn <= cross_hi_rad:",
                "elif False:",
            ),
        ),
    ),
    Mutation(
        "relations_targets_unsorted",
        "each ego's relations left in the order found, not by target",
        (("vvlp_sumo/relations.py", "while w > start[i] and out_g[w - 1] > gq:", "while False:"),),
    ),
    Mutation(
        "oncoming_on_any_road",
        "oncoming without the same-road lateral limit",
        (("vvlp_sumo/relations.py", " and abs(dx * cos_a[a] - dy * sin_a[a]) <= max_lateral_m", ""),),
    ),
    Mutation(
        "leaders_behind_kept",
        "SUMO leaders behind the ego or far to its side kept as leaders",
        (("vvlp_sumo/relations.py", "    has = has[faced]\n", ""),),
    ),
    Mutation(
        "persons_not_occluders",
        "SUMO's pedestrians are not read (they occlude nothing)",
        (("vvlp_sumo/cosim/fleet_reader.py", "        if api.getIDCount() == 0:", "        if True:"),),
    ),
    Mutation(
        "truncate_drops_the_cut_instant",
        "a resume's cut drops the rows of the instant it continues after",
        (
            (
                "vvlp_sumo/recorder.py",
                'keep = frame[frame["time_s"] <= time_s + 1e-9]',
                'keep = frame[frame["time_s"] < time_s]',
            ),
        ),
    ),
    Mutation(
        "sigterm_resume_skips_a_step",
        "a resume after SIGTERM skips the first step after the cut",
        (
            (
                "vvlp_sumo/cosim/run_outputs.py",
                "recorder.truncate_after(table, -np.inf if last is None else last)",
                "recorder.truncate_after(table, -np.inf if last is None else last - 0.1)",
            ),
        ),
    ),
    Mutation(
        "regression_tolerance_blind_to_estimates",
        "the golden comparison's estimate tolerance a whole bound (1e7 x)",
        (("tests/test_regression.py", "TAU_ESTIMATE = DELTA * SNR_MAX", "TAU_ESTIMATE = 1.0"),),
    ),
    Mutation(
        "warn_gap_minus_min_gap",
        "the warnings' truth takes the gap without the follower's minGap",
        (
            (
                "vvlp_sumo/safety/run_safety.py",
                '"gap_m": np.where(leader[keep], r["gap_m"].to_numpy(), np.nan),',
                '"gap_m": np.where(leader[keep], r["gap_m"].to_numpy() - 2.5, np.nan),',
            ),
        ),
    ),
    Mutation(
        "warn_ttc_when_opening",
        "a TTC also where the gap opens (negative closing speed)",
        (
            (
                "vvlp_sumo/safety/measures.py",
                "np.where(closing_m_s > 0, np.maximum(gap_m, 0.0) / closing_m_s, np.nan)",
                "np.where(closing_m_s != 0, np.maximum(gap_m, 0.0) / closing_m_s, np.nan)",
            ),
        ),
    ),
    Mutation(
        "warn_episodes_span_gaps",
        "an instant without a warning (or a fix) does not end an episode",
        (("vvlp_sumo/safety/episodes.py", "    new[1:] |= (t[1:] - t[:-1]) > 1.5 * step_s\n", ""),),
    ),
    Mutation(
        "warn_early_window_ignored",
        "a warning just before the true onset counts as false, the threat as missed",
        (("vvlp_sumo/safety/episodes.py", '>= row["onset_s"] - early_s - 1e-9', '>= row["onset_s"] - 1e-9'),),
    ),
    Mutation(
        "warn_latency_ahead",
        "a latency hands the ego future fixes",
        (("vvlp_sumo/safety/run_safety.py", 'assign(key=mine["key"] + shift)', 'assign(key=mine["key"] - shift)'),),
    ),
    Mutation(
        "warn_closing_from_truth",
        "the estimate-based closing speed is the true one (fixes not differenced)",
        (("vvlp_sumo/safety/run_safety.py", ' + (both[err] - both[err + "0"]).to_numpy() / period_s', ""),),
    ),
    Mutation(
        "warn_box_target_size_ignored",
        "the relative-motion TTC takes the target as a point (its rectangle left out)",
        (
            (
                "vvlp_sumo/safety/measures.py",
                "            radius += tgt[:, 0] * np.abs(dot(ahead)) + tgt[:, 1] * np.abs(dot(right))\n",
                "",
            ),
        ),
    ),
    Mutation(
        "warn_crossing_velocity_along_ego",
        "a crossing target's true velocity taken along the ego's heading, not its own",
        (("vvlp_sumo/safety/run_safety.py", 'base["vx_m_s"] = v_target * np.sin(h)', 'base["vx_m_s"] = 0.0 * h'),),
    ),
    Mutation(
        "control_engine_without_lag",
        "the engine applies the command at once (no first-order lag)",
        (("vvlp_sumo/control/engine.py", "alpha = dt_s / (self.tau_s + dt_s)", "alpha = 1.0"),),
    ),
    Mutation(
        "control_acc_gap_sign",
        "the ACC's gap term with the wrong sign",
        (
            (
                "vvlp_sumo/control/acc.py",
                "lambda_per_s * (h_s * v + standstill_m - g)",
                "lambda_per_s * (h_s * v + standstill_m + g)",
            ),
        ),
    ),
    Mutation(
        "control_vlp_gap_lateral",
        "the VLP gap taken from the fix's lateral coordinate",
        (
            (
                "vvlp_sumo/control/sources.py",
                'cur["tx1_xy_m"][np.maximum(row, 0), 1]',
                'cur["tx1_xy_m"][np.maximum(row, 0), 0]',
            ),
        ),
    ),
    Mutation(
        "control_latency_ignored",
        "the source latency is ignored",
        (("vvlp_sumo/control/sources.py", "self._delay = int(round(self.latency_s / self.dt_s))", "self._delay = 0"),),
    ),
    Mutation(
        "control_brake_policy_inert",
        "the brake outage policy does not brake",
        (
            (
                "vvlp_sumo/control/loop.py",
                'u = np.where(mode == "coast", -decel, u)',
                'u = np.where(mode == "coast", u, u)',
            ),
        ),
    ),
    Mutation(
        "control_hold_across_predecessors",
        "a held measurement outlives a change of predecessor (the controller drives on another car's gap)",
        (
            (
                "vvlp_sumo/control/sources.py",
                "changed = self._held_of != pred_index",
                "changed = np.zeros(self.n, bool)",
            ),
            (
                "vvlp_sumo/control/sources.py",
                "new = np.isfinite(arrived.gap_m) & (of == pred_index)",
                "new = np.isfinite(arrived.gap_m)",
            ),
        ),
    ),
    Mutation(
        "control_leader_without_lag",
        "the leader drives its profile's speed directly, past the engine lag",
        (
            (
                "vvlp_sumo/control/profiles.py",
                "return float(v_next[0]), float(u)",
                "return float(self.profile.speed_m_s(t1)), float(u)",
            ),
        ),
    ),
    Mutation(
        "shares_key_radix_swapped",
        "the study tables' group key mixes its columns' codes in the wrong radix (groups mislabelled)",
        (("vvlp_sumo/study/availability.py", "key = key * size + k", "key = key + k * size"),),
    ),
    Mutation(
        "counted_tables_method_last",
        "a study run's counted share tables order their rows with the method's code last in the key",
        (
            (
                "vvlp_sumo/study/run_tables.py",
                "whole = ((g // below) * n_m + code) * below + g % below",
                "whole = g * n_m + code",
            ),
        ),
    ),
    Mutation(
        "counted_shares_flag_once_per_group",
        "a study run's share counts mark a group once it has a flagged row instead of counting them",
        (("vvlp_sumo/study/method_counts.py", "out[g, k] += flags[k, r]", "out[g, k] |= flags[k, r]"),),
    ),
    Mutation(
        "horizontal_frames_on_grades",
        "the receivers' and lights' frames stay horizontal on a sloped road instead of pitching with the vehicle",
        (
            (
                "vvlp_sumo/geometry.py",
                "    if v.slope_rad is None:\n        return None\n    s = np.asarray(v.slope_rad, float)",
                "    if True:\n        return None\n    s = np.asarray(v.slope_rad, float)",
            ),
        ),
    ),
    Mutation(
        "levels_of_pitched_frames",
        "the level test of the lights reads the pitched face frames' heights instead of the world's",
        (("vvlp_sumo/cosim/plugin.py", "separated_levels(tx1, sep, pitch)", "separated_levels(tx1, sep, None)"),),
    ),
    Mutation(
        "vlp_across_state_load",
        "a run from a saved state begins VLP before SUMO's first step from it (across the restored poses' turn)",
        (
            (
                "vvlp_sumo/cosim/runner.py",
                "        if self.session.loaded_state and self.t_s == t_open:",
                "        if False:",
            ),
        ),
    ),
    Mutation(
        "outage_cdf_lower_corner",
        "the study report's outage CDF drawn at each duration's share before its own outages",
        (
            (
                "vvlp_sumo/report/study_report.py",
                "np.r_[1, np.cumsum(counts)] / values.size",
                "np.r_[1, np.cumsum(counts) - counts + 1] / values.size",
            ),
        ),
    ),
    Mutation(
        "counted_outages_unsorted",
        "a study run's counted outages left method by method instead of in pair and begin order",
        (
            (
                "vvlp_sumo/study/run_tables.py",
                "at = np.lexsort([begin_s, code, *(c[rows] for c in codes[::-1])])",
                "at = np.arange(rows.size)",
            ),
        ),
    ),
    Mutation(
        "availability_reason_largest",
        "a pair's reason without a fix is the largest of its face pairs', not the smallest",
        (
            (
                "vvlp_sumo/study/availability.py",
                "min_reason = np.minimum.reduceat(",
                "min_reason = np.maximum.reduceat(",
            ),
        ),
    ),
    Mutation(
        "availability_join_off_by_an_instant",
        "the availability join matches each relation-instant with the estimates of the next instant",
        (
            (
                "vvlp_sumo/study/availability.py",
                "    inst = np.searchsorted(instants, key)\n",
                "    inst = np.searchsorted(instants, key) + 1\n",
            ),
        ),
    ),
    Mutation(
        "replay_warning_closing_sign",
        "a replay's closing speed with the wrong sign (an approaching target reads as pulling away)",
        (
            (
                "vvlp_sumo/safety/replay_warnings.py",
                "closing[:, 1:] = -np.diff(gap_m, axis=1)",
                "closing[:, 1:] = np.diff(gap_m, axis=1)",
            ),
        ),
    ),
    Mutation(
        "concat_codes_unchecked",
        "parts' categorical codes concatenated as they are also where their categories differ",
        (
            (
                "vvlp_sumo/recorder.py",
                "    if all(longest[: len(d.categories)].equals(d.categories) for d in dtypes.values()):",
                "    if True:",
            ),
        ),
    ),
    Mutation(
        "vehicle_dtype_of_another_list",
        "the vehicle dtype cache serves another run's list of the same length",
        (("vvlp_sumo/schema.py", "    if owner is not registry_ids:\n", "    if owner is None:\n"),),
    ),
    Mutation(
        "compiled_normals_reversed",
        "the compiled standard normals fill their array from its end (numpy's values in another order)",
        (("vvlp_sumo/normals.py", "    _fill(rng, out.reshape(-1))", "    _fill(rng, out.reshape(-1)[::-1])"),),
    ),
    Mutation(
        "sumo_options_as_written",
        "a scenario's input files read from its .sumocfg as written, not as SUMO reads it (synonyms, no sections)",
        (
            (
                "vvlp_sumo/cosim/scenarios.py",
                "        _OPTIONS[key] = _sumos_copy(cfg) or SumoOptions(written, cfg.parent, False)",
                "        _OPTIONS[key] = SumoOptions(written, cfg.parent, False)",
            ),
        ),
    ),
    Mutation(
        "xml_includes_not_followed",
        "the files a scenario's XML inputs include (<include href>) not among its input files",
        (
            (
                "vvlp_sumo/cosim/scenarios.py",
                "        for included in xml_includes(path):",
                "        for included in []:",
            ),
        ),
    ),
    Mutation(
        "include_search_without_overlap",
        "the search for <include in an input file does not carry a block's tail over (split needles missed)",
        (("vvlp_sumo/cosim/scenarios.py", "            tail = chunk[-(len(needle) - 1) :]", '            tail = b""'),),
    ),
    Mutation(
        "flag_counts_of_the_first_flag",
        "a run table counts every method's flags as the first method's",
        (
            (
                "vvlp_sumo/study/method_counts.py",
                "            out[g, k] += flags[k, r]",
                "            out[g, k] += flags[0, r]",
            ),
        ),
    ),
    Mutation(
        "cell_map_lanes_wholly_inside",
        "the cell map draws only the lanes wholly inside the cells' extent (a lane crossing it left out)",
        (
            (
                "vvlp_sumo/report/cell_map.py",
                "    near = (hi[:, 0] >= x0) & (lo[:, 0] <= x1) & (hi[:, 1] >= y0) & (lo[:, 1] <= y1)",
                "    near = (lo[:, 0] >= x0) & (hi[:, 0] <= x1) & (lo[:, 1] >= y0) & (hi[:, 1] <= y1)",
            ),
        ),
    ),
)


def copy_tree(dst: Path) -> None:
    # tracked files and new ones not yet committed (but not ignored ones: .venv, outputs)
    files = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=REPO,
        capture_output=True,
        check=True,
    ).stdout
    for rel in filter(None, files.decode().split("\0")):
        src = REPO / rel
        if src.is_file():
            (dst / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / rel)


def run_suite(tree: Path, timeout_s: float, tests: list[str]) -> tuple[str, float, str]:
    """('pass' | 'fail' | 'timeout', wall seconds, the first failing test's id)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.perf_counter()
    try:
        r = subprocess.run(
            [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-o", "addopts=", *tests],
            cwd=tree,
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - t0, ""
    wall = time.perf_counter() - t0
    failed = [ln.split()[1] for ln in r.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
    return ("pass" if r.returncode == 0 else "fail"), wall, (failed[0] if failed else "")


def apply(tree: Path, mut: Mutation) -> dict[Path, str]:
    originals: dict[Path, str] = {}
    for rel, old, new in mut.edits:
        path = tree / rel
        text = path.read_text()
        originals.setdefault(path, text)
        if text.count(old) != 1:
            raise SystemExit(f"{mut.name}: expected the text once in {rel}, found {text.count(old)}: {old!r}")
        path.write_text(text.replace(old, new))
    return originals


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="comma-separated mutation names")
    ap.add_argument("--list", action="store_true", help="list the mutations and exit")
    ap.add_argument("--timeout", type=float, default=1200.0, help="per suite run [s]")
    ap.add_argument(
        "--tests",
        nargs="+",
        default=["tests"],
        help="test paths or node ids to run instead of the whole suite (while writing a test)",
    )
    args = ap.parse_args()
    if args.list:
        for m in MUTATIONS:
            print(f"{m.name:30s} {m.what}")
        return 0
    chosen = MUTATIONS
    if args.only:
        names = set(args.only.split(","))
        unknown = names - {m.name for m in MUTATIONS}
        if unknown:
            raise SystemExit(f"--only: unknown mutation(s) {', '.join(sorted(unknown))}; see --list")
        chosen = tuple(m for m in MUTATIONS if m.name in names)
    with tempfile.TemporaryDirectory(prefix="vvlp-mutation-") as tmp:
        tree = Path(tmp)
        copy_tree(tree)
        status, wall, first = run_suite(tree, args.timeout, args.tests)
        print(f"baseline (no mutation): {status} in {wall:.0f} s {first}", file=sys.stderr, flush=True)
        if status != "pass":
            print("the unmutated suite must pass first", file=sys.stderr)
            return 1
        rows = []
        for mut in chosen:
            originals = apply(tree, mut)
            try:
                status, wall, first = run_suite(tree, args.timeout, args.tests)
            finally:
                for path, text in originals.items():
                    path.write_text(text)
            verdict = {"fail": "caught", "pass": "NOT caught", "timeout": "timeout"}[status]
            rows.append((mut, verdict, wall, first))
            print(f"{mut.name}: {verdict} ({wall:.0f} s) {first}", file=sys.stderr, flush=True)
    print("| planted bug | caught? | first failing test | suite time to verdict |")
    print("|---|---|---|---|")
    for mut, verdict, wall, first in rows:
        print(f"| {mut.what} (`{mut.name}`) | {verdict} | `{first}` | {wall:.0f} s |")
    return 0 if all(v == "caught" for _, v, _, _ in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
