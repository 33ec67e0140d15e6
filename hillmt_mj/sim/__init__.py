"""Simulation: the MuJoCo and reference integrators, their states, traces and metrics."""
