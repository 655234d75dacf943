"""The analysis/ scripts that are studies, not wrappers of a subcommand (shared by the
tests of the command-line contracts and of the outputs)."""

STUDY_SCRIPTS = {
    "design_response.py": "regenerates the Markdown block of docs/controllers.md "
                          "(tests/test_design_response.py)",
    "sensor_lag.py": "regenerates the sensor-lag block of docs/controllers.md "
                     "(tests/test_sensor_lag.py)",
    "dwell.py": "regenerates the u1-dwell block of docs/controllers.md "
                "(tests/test_dwell_study.py)",
    "identify_coverage.py": "regenerates the coverage block of docs/identification.md "
                            "(tests/test_identify_coverage.py, tests/test_identify_calibration.py)",
    "identify_example.py": "regenerates the standstill example of docs/identification.md "
                           "by running its two commands (tests/test_identify.py)",
    "lean_step.py": "prints the lean-export study as Markdown, cited by docs/codegen.md "
                    "(its variants are tested in tests/test_fold.py)",
    "tuning_comparison.py": "prints the tuned-gain comparison of docs/rig_effects.md from "
                            "montecarlo --out folders (tests/test_tuning_realistic.py)",
    "solver_agreement.py": "prints the study under two plant integrators, the evidence for "
                           "the Monte-Carlo default solver (docs/simulation.md)",
    "spool_split.py": "prints what the exact-spool solver rk4_split saves on a noisy "
                      "Monte-Carlo run, on the simulator's ladder and the rig path's "
                      "(docs/simulation.md, loop/rig_step.py; its --quick run in "
                      "tests/test_spool_split.py)",
    "drop_accuracy.py": "prints where the fast paths' error through the §5.3 drop comes "
                        "from and what their ladder costs (smehs_sym/loop/plant_step.py; "
                        "tests/test_adaptive_rk4.py, tests/test_spool_split.py)",
}
"""analysis/*.py scripts that print or write a study (a generated part of the docs), not
a command's output: Markdown by design, tested where their study is."""
