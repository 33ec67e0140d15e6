"""Figure scripts of the paper replication: `python -m analysis.fig2 --tables DIR`."""
