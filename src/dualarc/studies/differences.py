"""Why the regenerated numbers differ from the thesis's, each reason with the experiment that
shows it (rendered in the report's "Why the numbers differ from the thesis" section).

Each entry: ``topic`` (the tables concerned), ``what`` (the difference seen), ``why``,
``evidence`` (a test, a command or the rows of the report that show it) and optionally
``compare`` (estimator, phase, turbulence, quantity, statistic): the report then quotes this
run's value beside the published one.
"""

from __future__ import annotations

__all__ = ["DIFFERENCES"]

DIFFERENCES: tuple[dict, ...] = (
    {"topic": "Tables 4.3-4.6, 4.8-4.43 (everything fed by the array attitude)",
     "what": "the signal-differencing array reproduces the published round-off errors "
             "(1e-14 deg) fed the true attitude and freezes at its initial value fed its own",
     "why": "once its misprints are corrected, every sensor reading cancels from the array's "
            "pitch and roll: the output is the reference attitude put in. The thesis put in "
            "the true attitude, so its EKF, complementary-filter and dead-reckoning tables "
            "measure filters given a perfect attitude sensor.",
     "evidence": "tests/test_thesis_array.py::test_signal_differencing_returns_the_reference_"
                 "attitude_for_any_readings (hypothesis, arbitrary readings) and "
                 "::test_closed_loop_signal_differencing_freezes_and_does_not_track; in this "
                 "report the rows array_signal_differencing (TRUTH-FED) against "
                 "array_sd_closed_loop"},
    {"topic": "Tables 4.8-4.36 (thesis EKF)",
     "what": "our truth-fed EKF errors are smaller than the published ones",
     "compare": ("ekf", "I", False, "pitch_error", "max_abs"),
     "why": "the thesis's attitude errors are those of a reference attitude that reaches the "
            "array one sample late (a Simulink unit delay between the attitude and the array "
            "block): fed so, the filter's pitch error in Phase I is the largest pitch change "
            "in one 0.01 s step (0.20 deg, published 0.206), on the manoeuvre axis only. No "
            "measurement noise R gives that pattern (R x1 and x10 are in the search; an "
            "independent review scaled it x1 to x1e6). Here the reference is the current "
            "sample, so the truth-fed EKF errors are far smaller.",
     "evidence": "dualarc study --as-published (Table 4.8 under reference_delay=1, "
                 "density=thesis, ekf_bias_initial_deg_s=0.1, 3 switches chosen from 128 "
                 "configurations searched: its 8 rows within a factor 1.5 in the search and "
                 "on a fresh seed) and dualarc study as-published-search; "
                 "tests/test_as_published.py::"
                 "test_unit_delay_moves_phase1_pitch_max_to_the_published_value"},
    {"topic": "Tables 4.8-4.21, q- and p-bias maxima",
     "what": "our bias-error maxima equal the initial bias (0.2 deg/s) where the thesis prints "
             "smaller ones",
     "compare": ("ekf", "I", False, "pitch_rate_bias_error", "max_abs"),
     "why": "the filter's bias estimate starts at zero, so the maximum bias error is the "
            "initial error. The thesis's started at 0.1 deg/s: Tables 4.10-4.13 print a "
            "maximum bias error of exactly (bias - 0.1) deg/s at every bias from 1 to 10 "
            "deg/s, which that start reproduces. Its Phase II/III bias errors of 1.8-2.8 "
            "deg/s come closest (a factor 2 to 4.5 instead of 33 to 50) with pitch and roll "
            "filtered as independent axes, whose bias states absorb the kinematic coupling "
            "of Eq 2.22; no tested configuration gets them within a factor 1.5.",
     "evidence": "tests/test_as_published.py::test_bias_estimate_started_at_0_1_gives_the_"
                 "thesis_pattern_bias_minus_0_1; dualarc study --as-published (the envelope "
                 "of every tried configuration per row); the bias figures"},
    {"topic": "every manoeuvre (Phases I-III)",
     "what": "time histories differ in detail from the thesis's figures",
     "why": "the control histories of the thesis are lost; ours are shaped by simple inner "
            "loops to the envelope the text states (about 20 deg/s pitch, 22 deg/s roll, up "
            "to 3.5 g, 10 s at 300 kt and 20,000 ft).",
     "evidence": "tests/test_scenarios.py::test_calm_air_envelope and "
                 "::test_turbulent_envelope_over_seeds; dualarc simulate --scenario phase3 "
                 "--turbulence none (prints the peaks)"},
    {"topic": "Tables 4.1-4.2 (rate-gyro imposed loading)",
     "what": "our errors are smaller than published",
     "compare": ("array_rate_based", "I", False, "pitch_error", "max_abs"),
     "why": "not the printed equation forms: wings level they change the angles by less than "
            "0.3 deg, and rolled, Eq 4.9's atan(tan theta / cos phi) adds pitch error, most "
            "in Phase III, while the published errors are about the same in every phase "
            "and axis, noise-like. Entering the noise variances as the power of Simulink "
            "noise blocks (standard deviation x 10) gives the published means (ratios "
            "0.69-0.98) but maxima 1.4-1.9 times the published: the thesis's maximum / "
            "mean is about 2 in every row, a white Gaussian error's about 4. No tested "
            "configuration gets within a factor 1.5 (the closest: 1.9 to 2.0).",
     "evidence": "tests/test_as_published.py::test_printed_rate_gyro_forms_matter_only_once_"
                 "the_aircraft_rolls; dualarc study --as-published (Tables 4.1/4.2 with the "
                 "max/mean shape); docs/thesis-deviations.md (Eqs 4.5-4.10)"},
    {"topic": "Tables 4.37-4.42 (complementary filter)",
     "what": "our errors are larger than published",
     "compare": ("complementary_filter", "I", False, "pitch_error", "max_abs"),
     "why": "the trigger threshold (0.0003 g) is a tenth of one sensor's noise (0.00387 g): two "
            "noisy neighbours agree within it anywhere within a degree or more of the true "
            "bisection, so each re-initialisation resets the filter to an attitude off by "
            "about 0.5 deg in the median and up to a few degrees. Fed a reference one sample "
            "late and with triggers that (almost) never fire, Table 4.41 comes to a factor "
            "1.3-1.5 and Table 4.39 to 2.2; a trigger that fires at all resets the filter by up "
            "to degrees, so these rows hinge on rare events. Table 4.37's 0.0008 deg of roll "
            "is below anything the filter gives with the gyro noise.",
     "evidence": "tests/test_thesis_array.py::test_triggers_fire_where_gravity_bisects_"
                 "neighbouring_sensors; the complementary-filter figures (trigger events "
                 "marked) and the trigger counts under Further metrics"},
    {"topic": "Table 4.43 (dead reckoning)",
     "what": "our position errors are larger than published",
     "compare": ("dead_reckoning", "I", False, "position_z_error", "max_abs"),
     "why": "dead reckoning integrates the gyro corrected by the EKF's bias estimate; ours "
            "starts at zero (an initial error of 0.2 deg/s). The published sizes follow from "
            "integrating the simulator's noise-free specific force and rates with the "
            "one-sample-late attitude (calm rows) and from measuring the error against the "
            "air-relative path, which in turbulence differs from the inertial one by the "
            "integrated gust (turbulent rows, 50-180 ft): the largest factor over the table "
            "falls from about 170 to about 9 (the calm Phase I y row, 0.0095 ft published).",
     "evidence": "tests/test_thesis_array.py::test_dead_reckoning_with_perfect_inputs_"
                 "reproduces_the_truth (exact with perfect inputs); the bias figures"},
    {"topic": "trim and every flight condition",
     "what": "trim elevator and angle of attack differ from a computation with the thesis's "
             "density",
     "why": "the thesis's air density (0.001496 slug/ft^3) is the ISA value at about 15,000 "
            "ft, not at the 20,000 ft it flies; dualarc uses ISA at the flown altitude and "
            "offers the thesis value as an option.",
     "evidence": "dualarc trim --density thesis against dualarc trim; "
                 "tests/test_plant.py::test_trim_at_thesis_condition"},
)
