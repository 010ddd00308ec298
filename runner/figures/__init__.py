"""figures"""

#: The figures of a run, as file stems in reading order (comparisons prefix `compare_`); each is
#: written as <stem>.pdf and <stem>.png.
NAMES = ("error_x", "error_y", "error_theta", "trajectory", "gain")
