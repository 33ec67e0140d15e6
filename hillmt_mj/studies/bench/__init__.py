"""`hillmt bench`: speed figures measured side by side."""
