"""parr-codegen: kinematic calibration of the 2-UPS/RRR ankle robot -> verified fixed-point C."""

__version__ = "0.1.0"
