"""Imports every problem-kind schema so that each registers itself in ``PROBLEM_KINDS``."""

from . import theta0, workspace  # noqa: F401
