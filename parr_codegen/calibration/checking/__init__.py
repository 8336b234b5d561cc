"""Checking and telling: validation on held-out data, the diff of two calibrations, the reports."""
