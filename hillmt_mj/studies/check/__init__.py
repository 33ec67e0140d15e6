"""Reference-vs-engine and table-vs-code regression checks: `hillmt check` and `hillmt_mj.testing`.

`compare.py` runs conditions on both integrators and scores each metric's
error over its tolerance; `against.py` re-runs a stored sweep table and
scores today's values against its own; `host.py` checks a unit on a user's
own single hinge against the reference at the equivalent paper condition;
`report.py` writes CHECK.md, the per-run CSV and their provenance.
"""
