"""The models a calibration holds, below every layer that reads them (inputs, calibration, codegen):
the paper's error polynomials and the actuators' Prandtl-Ishlinskii hysteresis."""
