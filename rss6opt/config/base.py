"""Building blocks of every schema: strict models, units, lengths, angles, vectors, poses.

Lengths are millimetres and angles radians inside rss6opt. A file may write a number (taken in
the file's unit, mm or rad) or an explicit unit form: ``{deg: 60}``, ``{rad: 1.05}``, ``{mm: 55}``,
``{cm: 5.5}``, ``{m: 0.055}``. Any other form is an error that says which forms are accepted.
"""

from __future__ import annotations

import difflib
import math
import warnings
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, WithJsonSchema, model_validator


class GeometryWarning(UserWarning):
    """A legal but unusual input (a non-unit axis, shared joints); the message names the field."""


ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
LENGTH_UNITS = {"mm": 1.0, "cm": 10.0, "m": 1000.0}


class StrictModel(BaseModel):
    """A model that refuses unknown keys (suggesting the close name) and non-finite numbers."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True)

    @model_validator(mode="before")
    @classmethod
    def _reject_unknown_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            known = set(cls.model_fields)
            for field in cls.model_fields.values():
                if field.alias:
                    known.add(field.alias)
            unknown = [k for k in data if k not in known]
            if unknown:
                key = unknown[0]
                close = difflib.get_close_matches(str(key), sorted(known), n=1, cutoff=0.6)
                hint = f"; did you mean '{close[0]}'?" if close else ""
                raise ValueError(
                    f"unknown key '{key}'{hint} (allowed: {', '.join(sorted(known))})"
                )
        return data


def _finite(value: float, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected {what}, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"expected a finite {what}, got {value!r}")
    return value


def _with_unit(value: Any, units: dict[str, float], default: str, quantity: str) -> float:
    forms = ", ".join(f"{{{u}: x}}" for u in units)
    if isinstance(value, dict):
        if len(value) != 1:
            raise ValueError(f"expected one unit key ({forms}), got {value!r}")
        ((unit, number),) = value.items()
        if unit not in units:
            raise ValueError(
                f"unit '{unit}' is not a {quantity} unit; write a number in {default} or one "
                f"of {forms}"
            )
        return _finite(number, f"a number of {unit}") * units[unit]
    if isinstance(value, str):
        raise ValueError(
            f"expected a number in {default} or one of {forms}, got the text {value!r}"
        )
    return _finite(value, f"a number in {default}")


def parse_angle(value: Any) -> float:
    """Angle in rad from a number (rad) or ``{deg: x}`` / ``{rad: x}``."""
    return _with_unit(value, ANGLE_UNITS, "rad", "angle")


def parse_length(value: Any) -> float:
    """Length in mm from a number (mm) or ``{mm: x}`` / ``{cm: x}`` / ``{m: x}``."""
    return _with_unit(value, LENGTH_UNITS, "mm", "length")


def _positive_length(value: Any) -> float:
    length = parse_length(value)
    if length <= 0.0:
        raise ValueError(f"expected a positive length in mm, got {length:g}")
    return length


def _vector3(value: Any) -> tuple[float, float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise ValueError(f"expected a list of three numbers [x, y, z], got {value!r}")
    return tuple(_finite(v, "a number") for v in value)  # type: ignore[return-value]


def _pose(value: Any) -> tuple[float, ...]:
    if isinstance(value, dict):
        allowed = {"position", "orientation"}
        if set(value) - allowed or "position" not in value:
            raise ValueError(
                "expected [x, y, z, roll, pitch, yaw] or {position: [x, y, z], "
                f"orientation: [roll, pitch, yaw]}}, got keys {sorted(value)}"
            )
        value = list(value["position"]) + list(value.get("orientation", [0.0, 0.0, 0.0]))
    if not isinstance(value, (list, tuple)) or len(value) != 6:
        raise ValueError(
            f"expected a pose [x, y, z, roll, pitch, yaw] (mm, rad), got {value!r}"
        )
    return tuple([parse_length(v) for v in value[:3]] + [parse_angle(v) for v in value[3:]])


def _angles6(value: Any) -> tuple[float, ...]:
    if isinstance(value, dict) and set(value) == {"deg"} and isinstance(value["deg"], list):
        value = [{"deg": v} for v in value["deg"]]
    if not isinstance(value, (list, tuple)) or len(value) != 6:
        n = len(value) if isinstance(value, (list, tuple)) else type(value).__name__
        raise ValueError(
            f"expected six angles, one per chain (rad, or {{deg: x}} each, or {{deg: [six]}}), "
            f"got {n}{' values' if isinstance(n, int) else ''}"
        )
    return tuple(parse_angle(v) for v in value)


def _pose_or_home(value: Any):
    if value == "home":
        return "home"
    try:
        return _pose(value)
    except ValueError as exc:
        raise ValueError(f"expected 'home' or a pose: {exc}") from None


_ANGLE_SCHEMA = {
    "anyOf": [
        {"type": "number", "description": "radians"},
        {"type": "object", "properties": {"deg": {"type": "number"}}, "required": ["deg"],
         "additionalProperties": False},
        {"type": "object", "properties": {"rad": {"type": "number"}}, "required": ["rad"],
         "additionalProperties": False},
    ]
}
_LENGTH_SCHEMA = {
    "anyOf": [{"type": "number", "description": "millimetres"}]
    + [
        {"type": "object", "properties": {u: {"type": "number"}}, "required": [u],
         "additionalProperties": False}
        for u in LENGTH_UNITS
    ]
}
_VECTOR_SCHEMA = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
_POSE_SCHEMA = {
    "anyOf": [
        {"type": "array", "minItems": 6, "maxItems": 6,
         "description": "[x, y, z, roll, pitch, yaw] in mm and rad"},
        {"type": "object", "properties": {"position": _VECTOR_SCHEMA,
                                          "orientation": _VECTOR_SCHEMA},
         "required": ["position"], "additionalProperties": False},
    ]
}

Angle = Annotated[float, BeforeValidator(parse_angle), WithJsonSchema(_ANGLE_SCHEMA)]
"""An angle in rad (a number, or ``{deg: x}`` / ``{rad: x}``)."""

Length = Annotated[float, BeforeValidator(parse_length), WithJsonSchema(_LENGTH_SCHEMA)]
"""A length in mm (a number, or ``{mm: x}`` / ``{cm: x}`` / ``{m: x}``)."""

PositiveLength = Annotated[
    float, BeforeValidator(_positive_length),
    WithJsonSchema({**_LENGTH_SCHEMA, "description": "a positive length (mm)"}),
]
Vector3 = Annotated[
    tuple[float, float, float], BeforeValidator(_vector3), WithJsonSchema(_VECTOR_SCHEMA)
]
Pose = Annotated[tuple[float, ...], BeforeValidator(_pose), WithJsonSchema(_POSE_SCHEMA)]
"""A pose ``[x, y, z, roll, pitch, yaw]`` (mm, rad); ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""

Angles6 = Annotated[
    tuple[float, ...], BeforeValidator(_angles6),
    WithJsonSchema({"type": "array", "minItems": 6, "maxItems": 6,
                    "description": "six angles (rad or {deg: x} each)"}),
]
"""Six angles, one per chain (rad; each may be ``{deg: x}``, or ``{deg: [six values]}``)."""

PoseOrHome = Annotated[
    Any, BeforeValidator(_pose_or_home),
    WithJsonSchema({"anyOf": [{"const": "home"}, _POSE_SCHEMA]}),
]
"""``'home'`` or a pose."""


def positive_entries(what: str):
    """A field validator refusing any entry ``<= 0``: "expected {what}, got [...]"."""

    def check(value):
        if any(x <= 0 for x in value):
            raise ValueError(f"expected {what}, got {list(value)}")
        return value

    return check


def warn(path: str, message: str) -> None:
    """Emit a :class:`GeometryWarning` naming the field path."""
    warnings.warn(f"{path}: {message}", GeometryWarning, stacklevel=2)
