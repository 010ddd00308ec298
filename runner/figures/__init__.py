"""figures"""

#: The figures of a run, as file stems in reading order (comparisons prefix `compare_`); each is
#: written as <stem>.pdf and <stem>.png.
NAMES = ("error_x", "error_y", "error_theta", "trajectory", "gain")
#: The reviewer's figures of a run (`runner.figures.review`), in reading order; some only when there
#: is something to show.
REVIEW_NAMES = (
    "error_norm",
    "error_path",
    "commands",
    "estimation_error",
    "nees_nis",
    "disturbance_zoom",
    "trajectory_time",
)
#: Every figure a run may write, in reading order.
RUN_FIGURES = NAMES + REVIEW_NAMES
#: Every figure a comparison writes: the `compare_` kinds of NAMES, then `runner.figures.summary`'s.
SUMMARY_NAMES = ("compare_difference", "compare_iae_rms", "compare_table1")
COMPARISON_FIGURES = tuple(f"compare_{n}" for n in NAMES) + SUMMARY_NAMES
