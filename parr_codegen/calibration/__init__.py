"""Calibration: measurements (measurements.py, passes.py) and three jobs on them, one subpackage each: virtual/ (a
virtual robot that makes data), fitting/ (the models from the data), checking/ (validation, diff, reports)."""
