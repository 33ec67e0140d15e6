"""Studies built on sweeps and runs: the replication, phase map, extensions, frog, benchmark."""
