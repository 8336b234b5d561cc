"""Fitting: measurements -> the paper's polynomials or the actuator model, with their statistics."""
