"""Imports every problem-kind schema so that each registers itself in ``PROBLEM_KINDS``."""

from . import workspace  # noqa: F401
