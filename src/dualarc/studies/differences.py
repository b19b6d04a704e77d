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
     "why": "with a perfect attitude measurement the error is set by the measurement noise R, "
            "which the thesis never states; ours uses one accelerometer's noise (0.00387 g) "
            "for the gravity direction.",
     "evidence": "MekfParameters.table_4_7 in dualarc.estimators.mekf (the R used); the ekf "
                 "rows of Tables 4.8-4.21 here"},
    {"topic": "Tables 4.8-4.21, q- and p-bias maxima",
     "what": "our bias-error maxima equal the initial bias (0.2 deg/s) where the thesis prints "
             "smaller ones",
     "compare": ("ekf", "I", False, "pitch_rate_bias_error", "max_abs"),
     "why": "the filter's bias estimate starts at zero, so the maximum bias error is the "
            "initial error; the thesis does not say how its bias estimate started.",
     "evidence": "the bias figures (bias estimate against the true 0.2 deg/s from t = 0)"},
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
     "why": "we implement the consistent form of Eqs 4.5-4.10 averaged over all listed "
            "sensors; the printed forms carry a wrong sign on the rate bracket and Eq 4.9 "
            "returns atan(tan theta / cos phi), which is not theta once the aircraft rolls.",
     "evidence": "tests/test_thesis_array.py::test_rate_gyro_variant_is_exact_with_perfect_"
                 "data; docs/thesis-deviations.md (Eqs 4.5-4.10)"},
    {"topic": "Tables 4.37-4.42 (complementary filter)",
     "what": "our errors are larger than published",
     "compare": ("complementary_filter", "I", False, "pitch_error", "max_abs"),
     "why": "the trigger threshold (0.0003 g) is a tenth of one sensor's noise (0.00387 g): two "
            "noisy neighbours agree within it anywhere within a degree or more of the true "
            "bisection, so each re-initialisation resets the filter to an attitude off by "
            "about 0.5 deg in the median and up to a few degrees.",
     "evidence": "tests/test_thesis_array.py::test_triggers_fire_where_gravity_bisects_"
                 "neighbouring_sensors; the complementary-filter figures (trigger events "
                 "marked) and the trigger counts under Further metrics"},
    {"topic": "Table 4.43 (dead reckoning)",
     "what": "our position errors are larger than published",
     "compare": ("dead_reckoning", "I", False, "position_z_error", "max_abs"),
     "why": "dead reckoning integrates the gyro corrected by the EKF's bias estimate; ours "
            "starts at zero (an initial error of 0.2 deg/s), and the thesis's smaller published "
            "bias errors imply a better start that it does not describe.",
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
