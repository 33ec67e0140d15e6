"""The MJCF model files, installed as package data of `hillmt_mj.mjcf` (see hillmt_mj.model)."""
