"""Checks of user input shared by every environment: the action policy, flags, numbers and reset options.

Action policy (documented in each env's class docstring, "Action validation"): an action must be a real
numeric array of exactly the action space's shape (a list is converted; no broadcasting of scalars, no extra
axes, no complex, bool or object entries); a NaN or infinite element raises :class:`ValueError` naming the
action and the offending index (Gymnasium's passive checker only warns, and an agent emitting NaN is a bug the
user must see); finite values outside the box are clipped to it.
"""

from __future__ import annotations

import math
from typing import Any
from collections.abc import Sequence

import numpy as np

_REAL_KINDS = "fiu"


class StateVersionError(ValueError):
    """A pickled env state written by another version of this package whose layout this version cannot restore
    (e.g. a training checkpoint's envs); the message names both layouts."""


def check_action(action: Any, shape: tuple[int, ...], low: float = -1.0, high: float = 1.0, *,
                 name: str = "action", row: str = "env", labels: Sequence[str] | None = None) -> np.ndarray:
    """``action`` as a real array of ``shape`` within ``[low, high]`` (module docstring for the policy): the
    array itself if it already is one, else a float64 copy clipped to the box.

    For a batch (``len(shape) == 2``) the error names the row (``row`` 3) and the index within it;
    ``labels`` (one per action index) are added to the message, e.g. the gain a slot drives.
    """
    if type(action) is np.ndarray and action.dtype.kind == "f" and action.shape == shape:
        # the common case, a well-formed action, returned as it is: a NaN fails every comparison, so it takes
        # the full check below, as does an infinite or out-of-box element
        a = action
        if a.size <= 16:  # a plain loop over the values: cheaper than numpy's per-call overhead
            for v in a.tolist() if len(shape) == 1 else a.ravel().tolist():
                if not low <= v <= high:
                    break
            else:
                return a
        elif low <= a.min() and a.max() <= high:  # min and max propagate a NaN
            return a
    else:
        try:
            a = np.asarray(action)
        except (TypeError, ValueError) as exc:  # ragged nested sequences
            raise ValueError(f"{name} must be a real numeric array of shape {shape}, got {action!r} ({exc})") \
                from None
        if a.dtype.kind not in _REAL_KINDS:
            raise ValueError(f"{name} must be a real numeric array of shape {shape}, got dtype {a.dtype} "
                             f"({action!r})")
        if a.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got shape {a.shape}")
    if a.dtype.kind == "f" and not np.isfinite(a).all():
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        value = float(a[bad])
        label = f"{labels[bad[-1]]!r}" if labels is not None else ""
        if len(bad) == 2:
            where = f"{name}[{bad[0]}, {bad[1]}] ({row} {bad[0]}, index {bad[1]}{', ' + label if label else ''})"
        else:
            where = f"{name}[{', '.join(map(str, bad))}]{' (' + label + ')' if label else ''}"
        raise ValueError(f"{where} is {value!r}: actions must be finite (a NaN or infinite action is a bug "
                         "in the agent)")
    return np.clip(a.astype(np.float64, copy=False), low, high)


def check_bool(name: str, value: Any) -> bool:
    """``value`` if it is a bool (or numpy bool); else ValueError naming ``name`` (no truthiness: "no" is not
    False)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_number(name: str, value: Any, *, low: float | None = None, high: float | None = None,
                 low_open: bool = False, integer: bool = False) -> float:
    """``value`` as a float (int if ``integer``), finite and within ``[low, high]`` (``(low, high]`` if
    ``low_open``); else ValueError naming ``name``. Bools and strings are refused."""
    kinds = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, kinds):
        kind = "an integer" if integer else "a number"
        raise ValueError(f"{name} must be {kind}, got {value!r}")
    v = int(value) if integer else float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (v <= low if low_open else v < low):
        raise ValueError(f"{name} must be {'>' if low_open else '>='} {low:g}, got {value!r}")
    if high is not None and v > high:
        raise ValueError(f"{name} must be <= {high:g}, got {value!r}")
    return v


def check_options(options: Any) -> dict:
    """A copy of reset ``options`` (None -> {}); anything but a dict (or None) is a ValueError naming it."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict of reset options or None, got {options!r}")
    return dict(options)
