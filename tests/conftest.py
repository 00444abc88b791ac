"""Test-wide settings.

Hypothesis runs with a fixed seed under CI (``CI`` set, or ``HYPOTHESIS_PROFILE=ci``)
so that a run there is reproducible, and with fresh random examples on a developer's
machine (profile ``dev``), so that repeated local runs keep exploring. A failure prints
the example and a ``@reproduce_failure`` blob in both.
"""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev"))


# The long members of a test family run in the slow suite (`python -m pytest -q -m slow`);
# the default suite keeps one representative of each, so every module is still checked
# there on a short run. Each costs 5-50 s, most of it compiling a loop structure of its own.
SLOW_TESTS = (
    # the whole-protocol and every-executor runs of the runner and the plug-ins (the default suite keeps the
    # serial run_many tests, a user's law through build_loop and run_scenario, and the own-law page)
    "tests/test_guidance.py::test_user_law_through_the_fair_protocol",
    "tests/test_guidance.py::test_user_law_runs_through_run_many",
    "tests/test_run_many.py::test_same_seed_same_result_whatever_the_executor[processes]",
    "tests/test_run_many.py::test_specs_whose_parameters_change_the_loop_structure_are_not_batched_together",
    "tests/test_run_many.py::test_batched_runs_are_the_runs_alone",
    "tests/test_run_many.py::test_a_built_loop_runs_with_its_overrides_as_simulate_params",
    "tests/test_reproduce.py::test_stages_on_workers_give_the_same_report",
    # the quick low-sideslip study (its stage runs in the quick report too) and the own-law page
    "tests/test_low_sideslip.py::test_quick_mode_writes_its_files",
    "tests/test_low_sideslip.py::test_quick_mode_calm_variant_under_the_bound",
    "tests/test_own_law.py::test_own_law_page_runs",
    "tests/test_faults.py::test_loop_under_an_outage_dead_reckons_and_logs_it",
    "tests/test_faults.py::test_loop_with_a_lost_thruster_stays_inside_the_remaining_moment",
    "tests/test_loops.py::test_make_tables_quick_writes_the_contracted_json",
    "tests/test_navigation.py::test_navigation_study_quick",
    "tests/test_initial_state.py::test_no_loop_diverges_from_large_starts[user-",
    "tests/test_initial_state.py::test_no_loop_diverges_from_large_starts[paper-eso-los",
    "tests/test_initial_state.py::test_no_loop_diverges_from_large_starts[paper-alos",
    "tests/test_initial_state.py::test_no_loop_diverges_from_large_starts[paper-ilos",
    "tests/test_initial_state.py::test_no_loop_diverges_from_large_starts[paper-los-true-beta",
    "tests/test_initial_state.py::test_full_matrix_vessel_starts_and_stays_bounded[alos]",
    "tests/test_initial_state.py::test_full_matrix_vessel_starts_and_stays_bounded[ilos]",
    "tests/test_initial_state.py::test_full_matrix_vessel_starts_and_stays_bounded[eso-los]",
    "tests/test_initial_state.py::test_full_matrix_vessel_starts_and_stays_bounded[los-true-beta]",
    "tests/test_fair_comparison.py::test_filtered_regime_runs_the_filters_at_the_scenario_step",
    "tests/test_heading_lag.py::test_every_law_holds_a_straight_with_the_limits_on_at_its_defaults[alos]",
    "tests/test_heading_lag.py::test_every_law_holds_a_straight_with_the_limits_on_at_its_defaults[ilos]",
    "tests/test_heading_lag.py::test_every_law_holds_a_straight_with_the_limits_on_at_its_defaults[eso-los]",
    "tests/test_heading_lag.py::test_every_law_holds_a_straight_with_the_limits_on_at_its_defaults[los-true-beta]",
    "tests/test_campaign.py::test_one_and_two_workers_and_a_running_scheduler",
    "tests/test_campaign.py::test_same_seeds_give_the_same_table[.parquet]",
    "tests/test_position_filter.py::test_block_error_within_its_covariance_and_below_the_raw_fix[0.0]",
    "tests/test_loops.py::test_short_run_bounded_and_converges[straight-ilos]",
    "tests/test_loops.py::test_short_run_bounded_and_converges[straight-alos]",
    "tests/test_loops.py::test_short_run_bounded_and_converges[straight-eso-los]",
    "tests/test_loops.py::test_short_run_bounded_and_converges[straight-los-true-beta]",
    "tests/test_scenario_file.py::test_run_case_equals_run_scenario_on_the_route_without_obstacles[nav-noise-density]",
    "tests/test_scenario_file.py::test_run_case_equals_run_scenario_on_the_route_without_obstacles[ilos-gain]",
    "tests/test_scenario_file.py::test_progress_run_in_pieces_is_the_same_run",
    "tests/test_interrupts.py::test_kill_9_and_ctrl_c_of_a_run_leave_the_old_or_the_new_run",
    "tests/test_loops.py::test_short_run_bounded_and_converges[curved-alos]",
    "tests/test_loops.py::test_short_run_bounded_and_converges[curved-ilos]",
    "tests/test_loops.py::test_short_run_bounded_and_converges[curved-eso-los]",
    "tests/test_loops.py::test_short_run_bounded_and_converges[curved-los-true-beta]",
    "tests/test_actuator.py::test_saturation_holds_in_every_loop_and_the_step_stays_bounded[alos]",
    "tests/test_actuator.py::test_saturation_holds_in_every_loop_and_the_step_stays_bounded[ilos]",
    "tests/test_actuator.py::test_saturation_holds_in_every_loop_and_the_step_stays_bounded[eso-los]",
    "tests/test_actuator.py::test_saturation_holds_in_every_loop_and_the_step_stays_bounded[los-true-beta]",
    "tests/test_monte_carlo.py::test_quick_writes_its_files",
    "tests/test_linear_los.py::test_capture_option_compiles_and_matches_python",
    # long runs whose module keeps shorter ones in the default suite (each 6-19 s from an empty cache)
    "tests/test_defaults.py::test_the_shipped_feasible_scenario_keeps_the_path_with_the_defaults[",
    "tests/test_navigation.py::test_noise_free_sensors_raw_equal_default_and_filter_follows",
    "tests/test_loops.py::test_full_matrix_vessel_in_the_loops",
    "tests/test_actuator.py::test_tsm_with_the_supply_lag_limit_cycles_but_stays_bounded",
    "tests/test_actuator.py::test_with_the_supply_lag_the_loop_stays_bounded",
    "tests/test_campaign.py::test_resume_after_a_kill",
    "tests/test_monte_carlo.py::test_per_seed_values_equal_the_tables_for_that_seed",
    "tests/test_run_many.py::test_same_seed_same_result_whatever_the_executor[serial]",
    "tests/test_initial_state.py::test_no_loop_diverges_from_large_starts[paper-ft-eso-los-navigation]",
    "tests/test_position_filter.py::test_block_error_within_its_covariance_and_below_the_raw_fix[",
    # the fair comparison's tuning on a tiny budget (35 s) and everything built on it
    "tests/test_fair_comparison.py::test_tuning_is_deterministic_and_reports_its_stages",
    "tests/test_fair_comparison.py::test_command_line_tune_writes_the_same_file",
    "tests/test_fair_comparison.py::test_stage_writes_the_contracted_keys",
    "tests/test_fair_comparison.py::test_stage_summary_matches_the_table",
)


def pytest_collection_modifyitems(config, items):
    import pytest

    for item in items:
        if item.nodeid.startswith(SLOW_TESTS):
            item.add_marker(pytest.mark.slow)
