"""The package version, one place for every banner and --version."""

__version__ = "0.1.0"
