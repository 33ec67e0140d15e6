"""The swimming frog: mjcf/frog.xml, built from units, its study and its pictures."""
