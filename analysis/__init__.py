"""Figure scripts of the paper replication: `python -m hillmt_mj.analysis.fig2 --tables DIR`."""
