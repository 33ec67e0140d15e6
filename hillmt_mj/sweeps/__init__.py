"""Sweeps: grids, the table schema, the timestep choice, the runner and the folder store."""
