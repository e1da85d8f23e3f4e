"""Argument checks shared by the Python layer: each raises ValueError naming the argument."""
from __future__ import annotations

import numbers

import numpy as np


def _shape(a: np.ndarray) -> str:
    return str(tuple(a.shape))


#: dtype kinds accepted as real numbers: signed and unsigned integers, floating point
REAL_KINDS = "iuf"


def describe(x, raw: np.ndarray | None = None) -> str:
    """What x is, for an error message ("an array of complex128", "list of <U3", "str")."""
    if isinstance(x, np.ndarray):
        return f"an array of {x.dtype}"
    what = type(x).__name__
    if raw is not None and raw.ndim > 0:
        what += f" of {raw.dtype}"
    return what


def require_real(x, name: str) -> np.ndarray:
    """np.asarray(x) (no cast) when x is a real number or an array-like of real numbers; else a
    TypeError naming the argument — before any cast, so complex values never lose their imaginary
    part and strings, objects, datetimes and bools are never converted."""
    if x is None:
        raise TypeError(f"{name}: expected an array of numbers, got None")
    if isinstance(x, (bool, np.bool_)):
        raise TypeError(f"{name}: expected an array of real numbers (int or float), got bool")
    try:
        raw = np.asarray(x)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: expected an array of numbers, got {type(x).__name__} ({e})") from None
    if raw.dtype.kind not in REAL_KINDS:
        raise TypeError(f"{name}: expected an array of real numbers (int or float), got {describe(x, raw)}")
    return raw


def as_float_array(x, name: str) -> np.ndarray:
    """float64 array of x (TypeError naming the argument unless x is real numbers)."""
    return require_real(x, name).astype(np.float64, copy=False)


def finite(a: np.ndarray, name: str) -> np.ndarray:
    if not np.all(np.isfinite(a)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        where = f"index {bad[0]}" if len(bad) == 1 else f"index {bad}"
        raise ValueError(f"{name}: contains a non-finite value ({a[bad]}) at {where}")
    return a


def vector(x, name: str, n: int | None = None) -> np.ndarray:
    """1-D finite float64 array, of length n when given."""
    a = as_float_array(x, name)
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        want = f"({n},)" if n is not None else "(n,)"
        raise ValueError(f"{name}: expected shape {want}, got {_shape(a)}")
    return finite(a, name)


def rows(x, name: str, cols: int, what: str) -> np.ndarray:
    """(m, cols) finite float64 array."""
    a = as_float_array(x, name)
    if a.ndim != 2 or a.shape[1] != cols:
        raise ValueError(f"{name}: expected shape (m, {cols}) of {what}, got {_shape(a)}")
    return finite(a, name)


def scalar(x, name: str, low: float | None = None, high: float | None = None,
           low_open: bool = False) -> float:
    if isinstance(x, np.ndarray) and x.ndim == 0:
        require_real(x, name)
        x = x.item()
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (numbers.Real, np.floating, np.integer)):
        raise TypeError(f"{name}: expected a real number, got {type(x).__name__}")
    try:
        v = float(x)
    except OverflowError:
        raise ValueError(f"{name}: {x} is beyond the float range") from None
    if not np.isfinite(v):
        raise ValueError(f"{name}: expected a finite number, got a non-finite value ({v})")
    if low is not None and (v < low or (low_open and v == low)):
        raise ValueError(f"{name}: expected a value {'>' if low_open else '>='} {low}, got {v}")
    if high is not None and v > high:
        raise ValueError(f"{name}: expected a value <= {high}, got {v}")
    return v


def c_tau(x, n: int, name: str = "c_tau"):
    """A scalar or (n,) array with every entry in [0, 1]; returns float or ndarray."""
    a = as_float_array(x, name)
    if a.ndim == 0:
        v = scalar(a, name)
        if not 0.0 <= v <= 1.0:
            raise ValueError(f"{name} = {v} is outside [0, 1]")
        return v
    if a.ndim != 1 or a.shape[0] != n:
        raise ValueError(f"{name}: expected a scalar or shape ({n},), got {_shape(a)}")
    finite(a, name)
    out = (a < 0.0) | (a > 1.0)
    if out.any():
        i = int(np.argmax(out))
        raise ValueError(f"{name}[{i}] = {a[i]} is outside [0, 1]")
    return a


def quaternion(x, name: str) -> np.ndarray:
    """(4,) finite non-zero quaternion (x, y, z, w), returned normalised."""
    a = vector(x, name, 4)
    scale = float(np.max(np.abs(a)))           # scaled first: entries near the float range do not overflow
    if scale * (np.linalg.norm(a / scale) if scale > 0 else 0.0) < 1e-12:
        raise ValueError(f"{name}: the quaternion (x, y, z, w) must be non-zero, got {a.tolist()}")
    a = a / scale
    return a / np.linalg.norm(a)


def quaternions(x, name: str) -> np.ndarray:
    """(m, 4) finite non-zero quaternions (x, y, z, w), returned normalised."""
    a = rows(x, name, 4, "quaternions (x, y, z, w)")
    if not a.shape[0]:
        return a
    scale = np.max(np.abs(a), axis=1, keepdims=True)   # scaled first: no overflow near the float range
    safe = np.where(scale > 0, scale, 1.0)
    with np.errstate(over="ignore"):                   # only compared with a small threshold
        norms = np.linalg.norm(a / safe, axis=1) * scale[:, 0]
    if norms.min() < 1e-12:
        i = int(np.argmin(norms))
        raise ValueError(f"{name}: the quaternion in row {i} is zero")
    b = a / safe
    return b / np.linalg.norm(b, axis=1, keepdims=True)


# ---------------------------------------------------------------- compiled classes and functions

def _split_top(s: str) -> list[str]:
    """Splits a signature's parameter list at the commas outside brackets and quotes."""
    out, depth, quote, cur = [], 0, None, []
    for ch in s:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
            continue
        cur.append(ch)
    if "".join(cur).strip():
        out.append("".join(cur).strip())
    return out


def _numeric_parameters(fn) -> list[tuple[str, bool]] | None:
    """(name, is_numeric) of each parameter of a pybind11 function, from its signature line
    (numeric: an array-like, float or int annotation); None when there is no single signature."""
    doc = (getattr(fn, "__doc__", None) or "").splitlines()
    if not doc or "(" not in doc[0] or doc[0].startswith("Overloaded"):
        return None
    head = doc[0]
    start = head.index("(") + 1
    depth, end = 1, start
    while end < len(head) and depth:
        depth += {"(": 1, ")": -1}.get(head[end], 0)
        end += 1
    params = []
    for p in _split_top(head[start:end - 1]):
        name, _, ann = p.partition(":")
        ann = ann.split("=")[0]
        params.append((name.strip().lstrip("*"),
                       any(k in ann for k in ("ArrayLike", "numpy", "SupportsFloat", "SupportsInt", "SupportsIndex"))
                       or ann.strip() in ("float", "int")))
    return params


def real_arguments(fn):
    """Wraps a compiled function so that every numeric parameter (array-like, float, int) is
    checked with ``require_real`` (TypeError naming it) before pybind11 casts it; None passes
    (optional arguments). A non-finite result (from finite input out of any physical range) is
    refused with ValueError naming the numeric arguments given. Functions without a single
    parseable signature are returned as is."""
    import functools

    params = _numeric_parameters(fn)
    if params is None or getattr(fn, "_psvf_real_arguments", False):
        return fn
    positional = [name for name, _ in params]
    numeric = {name for name, is_num in params if is_num}

    @functools.wraps(fn)
    def checked(*args, **kwargs):
        given = []
        for name, value in [*zip(positional, args), *kwargs.items()]:
            if name in numeric and value is not None:
                require_real(value, name)
                given.append(name)
        out = fn(*args, **kwargs)
        if not _all_finite(out):     # finite input, non-finite result: refused, naming what was given
            raise ValueError(f"{', '.join(given) or fn.__name__}: out of range (the result is not finite); "
                             "use values of physical size")
        return out

    checked._psvf_real_arguments = True
    return checked


def _all_finite(out) -> bool:
    if isinstance(out, np.ndarray):
        return out.dtype.kind not in "fc" or bool(np.all(np.isfinite(out)))
    if isinstance(out, float):
        return np.isfinite(out)
    if isinstance(out, dict):
        return all(_all_finite(v) for v in out.values())
    if isinstance(out, (list, tuple)):
        return all(_all_finite(v) for v in out)
    return True


def guard_compiled_class(cls) -> None:
    """Applies ``real_arguments`` in place to the constructor and every public method of a
    pybind11 class (its instances created anywhere then check their numeric arguments)."""
    for name, attr in list(vars(cls).items()):
        if (name == "__init__" or not name.startswith("_")) and type(attr).__name__ in (
                "instancemethod", "builtin_function_or_method"):
            setattr(cls, name, real_arguments(attr))
