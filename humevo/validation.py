"""Argument checks shared by the whole package: one place for every "must be ..." message.

In the spirit of scikit-image's ``skimage._shared.utils``: the engine, the preference
model, the widget and the command line call the same checks, so one kind of mistake gets
one message wherever it is made. Each ``check_*`` takes the value and the ``name`` to
print, returns the value normalised (a Python ``int``, ``float``, ``tuple``), and raises

- ``TypeError`` when the value is of the wrong kind, and
- ``ValueError`` when it is of the right kind but out of range,

with one line that names the argument, says what was expected and shows what was given,
e.g. ``population must be an integer >= 1, got 0``.

The ``parse_*`` functions turn text a person typed (a command-line option) into a value
for the checks, with messages in the same form; the CLI's argparse ``type=`` functions are
one-line wrappers over ``parse_*`` then ``check_*``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np

from humevo.limits import quote

__all__ = [
    "check_array",
    "check_bool",
    "check_choice",
    "check_float",
    "check_indices",
    "check_instance",
    "check_int",
    "check_rng",
    "check_selection",
    "parse_float",
    "parse_indices",
    "parse_int",
    "parse_mapping",
    "parse_number",
    "readonly",
]

_INTEGERS = (int, np.integer)
_REALS = (int, float, np.integer, np.floating)


def _given(value) -> str:
    return f"{type(value).__name__} {quote(value)}"


def _range(lo, hi, *, lo_open: bool = False, fmt=str) -> str:
    if hi is None or hi == math.inf:
        return f"> {fmt(lo)}" if lo_open else f">= {fmt(lo)}"
    if lo is None or lo == -math.inf:
        return f"<= {fmt(hi)}"
    return f"in ({fmt(lo)}, {fmt(hi)}]" if lo_open else f"in [{fmt(lo)}, {fmt(hi)}]"


# --------------------------------------------------------------------------- values


def check_int(value, name: str, *, lo: int | None = None, hi: int | None = None) -> int:
    """An integer (not a bool) in ``[lo, hi]``; either bound may be None (open)."""
    if isinstance(value, bool) or not isinstance(value, _INTEGERS):
        raise TypeError(f"{name} must be an integer, got {_given(value)}")
    value = int(value)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        expected = "" if lo is None and hi is None else " " + _range(lo, hi)
        raise ValueError(f"{name} must be an integer{expected}, got {value}")
    return value


def check_float(value, name: str, *, lo: float = 0.0, hi: float = math.inf,
                lo_open: bool = False) -> float:
    """A finite real number (not a bool) in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``)."""
    if isinstance(value, bool) or not isinstance(value, _REALS):
        raise TypeError(f"{name} must be a real number, got {_given(value)}")
    value = float(value)
    low_ok = value > lo if lo_open else value >= lo
    if not math.isfinite(value) or not low_ok or value > hi:
        expected = _range(lo, hi, lo_open=lo_open, fmt=lambda x: f"{x:g}")
        raise ValueError(f"{name} must be a finite number {expected}, got {quote(value)}")
    return value


def check_bool(value, name: str) -> bool:
    """A ``bool`` (or ``numpy.bool_``); 0 and 1 are not accepted."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a bool, got {_given(value)}")
    return bool(value)


def check_choice(value, name: str, choices) -> object:
    """One of ``choices`` (compared with ``==``)."""
    choices = tuple(choices)
    if isinstance(value, (list, dict, set, np.ndarray)) or value not in choices:
        raise ValueError(
            f"{name} must be one of {', '.join(map(repr, choices))}, got {quote(value)}"
        )
    return value


def check_instance(value, name: str, kind: type | tuple[type, ...], what: str | None = None):
    """``value`` if it is an instance of ``kind``; ``what`` names the kind in the message."""
    if not isinstance(value, kind):
        if what is None:
            kinds = kind if isinstance(kind, tuple) else (kind,)
            what = " or ".join(k.__name__ for k in kinds)
        raise TypeError(f"{name} must be a {what}, got {type(value).__name__}")
    return value


def check_rng(rng, name: str = "rng") -> np.random.Generator:
    """A ``numpy.random.Generator`` (private functions take no seeds: SPEC 7)."""
    if not isinstance(rng, np.random.Generator):
        raise TypeError(
            f"{name} must be a numpy.random.Generator (use numpy.random.default_rng(seed)), "
            f"got {type(rng).__name__}"
        )
    return rng


# --------------------------------------------------------------------------- figure indices


def check_indices(values, name: str, size: int | None = None, *, unique: bool = True,
                  within: str = "population") -> tuple[int, ...]:
    """Figure (or gene) indices into a collection of ``size``, as a tuple of ints.

    A single integer is one index. Every element must be an integer (not a bool) in
    ``[0, size)`` (``>= 0`` when ``size`` is None); with ``unique``, none may repeat.
    ``within`` names the collection in the message ("out of range for population of 12").
    """
    if isinstance(values, _INTEGERS) and not isinstance(values, bool):
        values = (values,)
    if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
        raise TypeError(
            f"{name} must be a sequence of integer indices, got {type(values).__name__}"
        )
    out: list[int] = []
    seen: set[int] = set()
    for value in np.asarray(list(values), dtype=object).ravel().tolist():
        if isinstance(value, bool) or not isinstance(value, _INTEGERS):
            raise TypeError(f"{name} must contain integer indices, got {_given(value)}")
        value = int(value)
        if size is None and value < 0:
            raise ValueError(f"{name} indices must be >= 0, got {value}")
        if size is not None and not 0 <= value < size:
            raise ValueError(f"{name} index {value} out of range for {within} of {size}")
        if unique and value in seen:
            raise ValueError(f"{name} index {value} given more than once")
        seen.add(value)
        out.append(value)
    return tuple(out)


def check_selection(selected, rejected, size: int, *,
                    allow_empty: bool = False) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Selected and rejected figure indices into a population of ``size``; disjoint.

    Without ``allow_empty`` at least one figure must be selected (there is nothing to
    breed from otherwise).
    """
    sel = check_indices(selected, "selected", size)
    rej = check_indices(rejected, "rejected", size)
    if not sel and not allow_empty:
        raise ValueError(
            "selected must name at least one figure to breed from, got an empty selection "
            "(use new_population() for a fresh random start)"
        )
    both = sorted(set(sel) & set(rej))
    if both:
        raise ValueError(f"figure {both[0]} is both selected and rejected")
    return sel, rej


# --------------------------------------------------------------------------- arrays


def _shape_text(shape) -> str:
    dims = ", ".join("*" if d is None else (d if isinstance(d, str) else str(d)) for d in shape)
    return f"({dims},)" if len(shape) == 1 else f"({dims})"


def check_array(value, name: str, shape, *, labels: Mapping[int, str] | None = None,
                finite: bool = True) -> np.ndarray:
    """``value`` as a float64 array of ``shape``; ``None`` in ``shape`` is any length.

    A trailing ``...`` at the start of ``shape`` allows leading batch axes
    (``(..., 3, 3)``). ``labels`` names free axes in the message (``{0: "P"}`` prints
    ``(P, 20)``). Non-numeric input is a ``TypeError``; a wrong shape, or (with
    ``finite``) NaN or infinity, a ``ValueError``, e.g.
    ``normals must have shape (5344, 3), got shape (12, 3)``.
    """
    shape = tuple(shape)
    batch = bool(shape) and shape[0] is Ellipsis
    fixed = shape[1:] if batch else shape
    shown = tuple((labels or {}).get(k, d) if d is None else d for k, d in enumerate(fixed))
    want = _shape_text(shown)
    if batch:
        want = "(..., " + want[1:]
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a numeric array of shape {want}, "
                        f"got {type(value).__name__}") from None
    if arr.dtype == object or arr.dtype == bool or not (
        np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)
    ):
        raise TypeError(f"{name} must be a numeric array of shape {want}, "
                        f"got {type(value).__name__} of dtype {arr.dtype}")
    tail = arr.shape[arr.ndim - len(fixed):] if arr.ndim >= len(fixed) else None
    ok = tail is not None and (batch or arr.ndim == len(fixed)) and all(
        d is None or d == t for d, t in zip(fixed, tail, strict=True)
    )
    if not ok:
        raise ValueError(f"{name} must have shape {want}, got shape {arr.shape}")
    arr = arr.astype(np.float64, copy=False)
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got NaN or inf")
    return arr


def readonly(arr, dtype=None) -> np.ndarray:
    """A read-only copy of ``arr`` (frozen results carry arrays nobody can change)."""
    arr = np.array(arr, dtype=dtype, copy=True)
    arr.flags.writeable = False
    return arr


# --------------------------------------------------------------------------- typed text


def parse_int(text: str, name: str) -> int:
    """An integer written as text, e.g. ``"12"``."""
    try:
        return int(str(text).strip())
    except ValueError:
        raise ValueError(f"{name} must be an integer, got {quote(text)}") from None


def parse_float(text: str, name: str) -> float:
    """A real number written as text, e.g. ``"0.25"``."""
    try:
        return float(str(text).strip())
    except ValueError:
        raise ValueError(f"{name} must be a number, got {quote(text)}") from None


def parse_number(text: str, name: str) -> int | float:
    """An integer if the text is one, else a real number: the checks then say which fits."""
    try:
        return int(str(text).strip())
    except ValueError:
        return parse_float(text, name)


def parse_indices(text: str, name: str) -> tuple[int, ...]:
    """Comma- or space-separated integers, e.g. ``"0,3,5"``; empty text means none."""
    items = [item for item in str(text).replace(",", " ").split() if item]
    try:
        return tuple(int(item) for item in items)
    except ValueError:
        raise ValueError(
            f"{name} must be comma-separated integers like 0,3,5, got {quote(text)}"
        ) from None


def parse_mapping(text: str, name: str) -> dict[str, float]:
    """``key=number`` pairs separated by commas, e.g. ``"segment=2,high_level=0.5"``."""
    out: dict[str, float] = {}
    for item in str(text).split(","):
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"{name} must look like key=number,key=number, got {quote(text)}")
        out[key.strip()] = parse_float(value, f"{name} {key.strip()}")
    return out
