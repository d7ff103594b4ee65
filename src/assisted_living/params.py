"""Node parameters: validated dataclasses built from a ``rospy.get_param("~")`` dict.

Defaults live in config/<node>.yaml (loaded by the launch files); the dataclass defaults
mirror them so library code and tests need no ROS. A bad or unknown parameter raises
ValueError naming it, and the node exits with that one line.
"""
import math
from dataclasses import fields
from typing import Mapping, Optional, Type, TypeVar

T = TypeVar("T")


def reject_unknown(params: Mapping, known, what: str = "parameter(s)") -> None:
    """Raise ValueError naming every key of ``params`` not in ``known`` (a typo in a YAML
    file must not be silently ignored)."""
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ValueError(f"unknown {what} {unknown}; known: {sorted(known)}")


def config_from_params(cls: Type[T], params: Mapping) -> T:
    """``cls(**params)`` for a dataclass ``cls``; unknown keys are an error."""
    reject_unknown(params, {f.name for f in fields(cls)})
    return cls(**dict(params))


def check_number(name: str, value, minimum: Optional[float] = None,
                 maximum: Optional[float] = None, strict: bool = False,
                 integer: bool = False) -> None:
    """Raise ValueError unless ``value`` is a finite number (an int if ``integer``) within
    ``[minimum, maximum]`` (``(minimum, maximum]`` if ``strict``)."""
    kinds = (int,) if integer else (int, float)
    ok = not isinstance(value, bool) and isinstance(value, kinds) and math.isfinite(value)
    if ok and minimum is not None:
        ok = value > minimum if strict else value >= minimum
    if ok and maximum is not None:
        ok = value <= maximum
    if not ok:
        kind = "an integer" if integer else "a number"
        low = "" if minimum is None else f" {'>' if strict else '>='} {minimum}"
        high = "" if maximum is None else f" <= {maximum}"
        raise ValueError(f"~{name} must be {kind}{low}{high}, not {value!r}")
