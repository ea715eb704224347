"""Imports every problem-kind schema so that each registers itself in ``PROBLEM_KINDS``."""
from . import direct_kinematics  # noqa: F401
