"""The MJCF models: files and names, `attach` and `add_drag`, numerics, finding units."""
