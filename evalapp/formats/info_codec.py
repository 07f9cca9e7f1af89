"""MineStudio v2's typed encoding of ``info`` values (manifest metadata, outcome, each step's info) in plain JSON.

JSON scalars stand for themselves; a mapping is ``{"type": "mapping", "items": [[key, value], ...]}`` (keys are
strings or integers), a list or tuple ``{"type": "list"|"tuple", "items": [...]}``, a NumPy array ``{"type":
"ndarray", "dtype", "shape", "data": base64}`` of a bool or number dtype. Decoding builds nothing but those
values: no class is imported and nothing is unpickled, so an untrusted file can only be malformed.
"""
from __future__ import annotations

import base64
import binascii
import math
from typing import Any

import numpy as np

NUMERIC_KINDS = "biuf"


def encode(value: object) -> Any:
    if value is None or isinstance(value, (str, bool, int)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"info value {value!r} is not finite")
        return value
    if isinstance(value, np.generic):
        return encode(value.item())
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in NUMERIC_KINDS:
            raise ValueError(f"info array of dtype {value.dtype} (only bool and number arrays are kept)")
        return {"type": "ndarray", "dtype": value.dtype.str, "shape": list(value.shape),
                "data": base64.b64encode(np.ascontiguousarray(value).tobytes()).decode("ascii")}
    if isinstance(value, dict):
        if any(isinstance(k, bool) or not isinstance(k, (str, int)) for k in value):
            raise ValueError("info mapping keys must be strings or integers")
        return {"type": "mapping", "items": [[k, encode(v)] for k, v in value.items()]}
    if isinstance(value, (list, tuple)):
        return {"type": "tuple" if isinstance(value, tuple) else "list", "items": [encode(v) for v in value]}
    raise ValueError(f"info value of type {type(value).__name__} cannot be encoded")


def decode(value: Any, where: str = "info") -> object:
    """The value ``encode`` gave ``value``; ValueError naming ``where`` (a path into the document) when malformed."""
    if value is None or isinstance(value, (str, bool, int)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{where}: not a finite number")
        return value
    if not isinstance(value, dict):
        raise ValueError(f"{where}: a bare JSON {type(value).__name__} where a typed value was expected")
    kind = value.get("type")
    if kind == "ndarray" and set(value) == {"type", "dtype", "shape", "data"}:
        return _array(value, where)
    if set(value) != {"type", "items"} or not isinstance(value["items"], list):
        raise ValueError(f"{where}: malformed typed value (keys {sorted(value)})")
    items = value["items"]
    if kind == "mapping":
        out: dict = {}
        for i, pair in enumerate(items):
            if (not isinstance(pair, list) or len(pair) != 2 or isinstance(pair[0], bool)
                    or not isinstance(pair[0], (str, int)) or pair[0] in out):
                raise ValueError(f"{where}: mapping entry {i} is not a [key, value] pair with a new key")
            out[pair[0]] = decode(pair[1], f"{where}.{pair[0]}")
        return out
    if kind in ("list", "tuple"):
        seq = [decode(v, f"{where}[{i}]") for i, v in enumerate(items)]
        return tuple(seq) if kind == "tuple" else seq
    raise ValueError(f"{where}: unknown typed value {kind!r}")


def _array(node: dict, where: str) -> np.ndarray:
    try:
        dtype = np.dtype(node["dtype"])
    except TypeError:
        raise ValueError(f"{where}: unknown array dtype {node['dtype']!r}") from None
    shape = node["shape"]
    if (dtype.kind not in NUMERIC_KINDS or not isinstance(shape, list)
            or any(type(n) is not int or n < 0 for n in shape)):
        raise ValueError(f"{where}: array of dtype {node['dtype']!r} and shape {shape!r} is not kept")
    try:
        raw = base64.b64decode(node["data"], validate=True)
    except (binascii.Error, TypeError):
        raise ValueError(f"{where}: array data is not base64") from None
    if math.prod(shape) * dtype.itemsize != len(raw):
        raise ValueError(f"{where}: array of shape {shape} has {len(raw)} bytes of data")
    return np.frombuffer(raw, dtype=dtype).reshape(shape).copy()
