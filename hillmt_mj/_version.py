"""The package version, in a module of its own: any module reads it without importing the public face."""

__version__ = "0.1.0"
