"""The one place the version is written; packaging and `runner.__version__` read it."""

VERSION = "0.2.0"
