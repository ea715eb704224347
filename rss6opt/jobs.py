"""Imports the module of every problem kind that can be solved, so that each registers its job."""

from . import theta0, workspace  # noqa: F401
