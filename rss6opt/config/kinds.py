"""Imports every problem-kind schema so that each registers itself in ``PROBLEM_KINDS``."""
# ruff: noqa: I001  (one import line per kind, in the order they were added)
from . import direct_kinematics  # noqa: F401
from . import max_range  # noqa: F401
from . import sweep  # noqa: F401
from . import workspace  # noqa: F401
from . import theta0  # noqa: F401
