"""sphapi: the sphlab HTTP service (FastAPI).  Importing this package never imports numba."""

__version__ = "0.1.0"
