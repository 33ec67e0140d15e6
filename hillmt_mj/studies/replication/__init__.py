"""The replication of Richards & Sawicki (2012): `hillmt replicate`, its claims and report."""
