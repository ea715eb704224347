"""Imports the module of every problem kind that can be solved, so that each registers its job."""
# ruff: noqa: I001  (one import line per kind, in the order they were added)

from .reports import direct_kinematics  # noqa: F401
from .reports import max_range  # noqa: F401
from .reports import sweep  # noqa: F401
from .reports import workspace  # noqa: F401
from .reports import theta0  # noqa: F401
