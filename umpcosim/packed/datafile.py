"""Data-only containers for saved states: reading one never runs code (unlike a pickle).

Used for the master's checkpoint files and for the FMUs' serialised FMU states. Layout (all
integers little-endian):

    magic                8 bytes   what the data is (each use has its own)
    format version       uint32    a reader reads exactly one version
    header length H      uint32
    payload length P     uint64
    header               H bytes   UTF-8 JSON: {"meta": {...}, "tree": node, "arrays": [...], "floats": i}
    payload              P bytes   the arrays' raw bytes, back to back, in the order of "arrays"
    checksum             32 bytes  SHA-256 of everything before it

"arrays" lists {"dtype": "<f8", "shape": [..], "order": "C" or "F"} (little-endian numeric and
bool dtypes only). "tree" is the saved value, as JSON nodes:

    null, true, false, a string, an integer   themselves
    [n, ...]                                   a list
    {"tuple": [n, ...]}                        a tuple
    {"dict": [[key, value], ...]}              a dict (any hashable keys: strings, tuples, ...)
    {"float": i}                               a Python float: element i of the float64 array "floats"
    {"ndarray": j}                             array j (a copy: writable, native byte order)
    {"numpy": j}                               a NumPy scalar: the 0-d array j
    {"bytes": j}                               bytes: the uint8 array j

Floats are stored as their eight bytes, never as text, so every value (NaN payloads and -0.0
included) comes back bit for bit. The checksum catches truncation and accidental corruption;
a deliberately altered file with a recomputed checksum can give wrong numbers, never code.
"""
from __future__ import annotations

import hashlib
import json
import math
import struct

import numpy as np

_PREAMBLE = struct.Struct("<8sIIQ")
_DIGEST = 32
MAX_DEPTH = 64
# little-endian (or byte-order-free) dtypes an array may have; no object or structured arrays
DTYPES = frozenset(np.dtype(t).newbyteorder("<").str
                   for t in ("?", "i1", "i2", "i4", "i8", "u1", "u2", "u4", "u8", "f4", "f8", "c8", "c16"))


class FormatError(ValueError):
    """The data is not a valid container of the expected kind; the message is one line."""


def dumps(magic: bytes, version: int, meta: dict, value) -> bytes:
    """The container of `value` (None, bool, int, str, float, bytes, NumPy arrays and scalars,
    and lists, tuples and dicts of them); meta is plain JSON (no floats) for the reader's checks."""
    assert len(magic) == 8
    enc = _Encoder()
    tree = enc.node(value, 0)
    floats = None
    if enc.floats:
        floats = enc.array(np.array(enc.floats, dtype=float))
    header = json.dumps({"meta": meta, "tree": tree, "arrays": enc.descr, "floats": floats},
                        separators=(",", ":"), ensure_ascii=True, allow_nan=False).encode("ascii")
    payload = b"".join(enc.blobs)
    body = _PREAMBLE.pack(magic, version, len(header), len(payload)) + header + payload
    return body + hashlib.sha256(body).digest()


def loads(data: bytes, magic: bytes, version: int, what: str) -> tuple[dict, object]:
    """(meta, value) of a container written by dumps; raises FormatError with one line saying
    what is wrong ("not an umpcosim checkpoint", "truncated ...", "format version 9, this
    version reads 1", "checksum mismatch ..."). `what` names the kind in those messages."""
    data = bytes(data)
    n = len(data)
    if n == 0:
        raise FormatError(f"not {what} (empty)")
    if data[:8] != magic:
        if n < 8 and magic.startswith(data):
            raise FormatError(f"truncated ({n} bytes)")
        if data[:1] == b"\x80":
            raise FormatError(f"not {what} (a Python pickle, which is not read: loading one can run code)")
        raise FormatError(f"not {what}")
    if n < 12:
        raise FormatError(f"truncated ({n} bytes)")
    found = struct.unpack_from("<I", data, 8)[0]
    if found != version:
        raise FormatError(f"format version {found}, this version reads {version}")
    if n < _PREAMBLE.size:
        raise FormatError(f"truncated ({n} bytes)")
    _, _, h, p = _PREAMBLE.unpack_from(data)
    end = _PREAMBLE.size + h + p
    if n < end + _DIGEST:
        raise FormatError(f"truncated ({n} of {end + _DIGEST} bytes)")
    if n > end + _DIGEST:
        raise FormatError(f"trailing data ({n - end - _DIGEST} bytes past the end; the data is corrupt or was altered)")
    if hashlib.sha256(memoryview(data)[:end]).digest() != data[end:]:
        raise FormatError("checksum mismatch (the data is corrupt or was altered)")
    try:
        header = json.loads(data[_PREAMBLE.size:_PREAMBLE.size + h].decode("utf-8"))
    except (ValueError, RecursionError) as e:
        raise FormatError(f"malformed header: {e}") from None
    try:
        return _decode(header, memoryview(data)[_PREAMBLE.size + h:end])
    except FormatError:
        raise
    except (ValueError, TypeError, KeyError, IndexError, OverflowError, RecursionError) as e:
        raise FormatError(f"malformed content: {e}") from None


class _Encoder:
    def __init__(self):
        self.descr: list[dict] = []
        self.blobs: list[bytes] = []
        self.floats: list[float] = []

    def array(self, a: np.ndarray) -> int:
        dt = a.dtype.newbyteorder("<") if a.dtype.byteorder != "|" else a.dtype
        if dt.str not in DTYPES or type(a) is not np.ndarray:
            raise TypeError(f"cannot store an array of type {type(a).__name__} and dtype {a.dtype}")
        order = "F" if a.ndim > 1 and a.flags.f_contiguous and not a.flags.c_contiguous else "C"
        self.descr.append({"dtype": dt.str, "shape": list(a.shape), "order": order})
        self.blobs.append(a.astype(dt, copy=False).tobytes(order=order))
        return len(self.descr) - 1

    def node(self, x, depth: int):
        if depth > MAX_DEPTH:
            raise TypeError("nested too deeply")
        if x is None or type(x) in (bool, int, str):
            return x
        if type(x) is float:
            self.floats.append(x)
            return {"float": len(self.floats) - 1}
        if isinstance(x, np.ndarray):
            return {"ndarray": self.array(x)}
        if isinstance(x, np.generic):
            return {"numpy": self.array(np.asarray(x))}
        if type(x) is bytes:
            return {"bytes": self.array(np.frombuffer(x, dtype=np.uint8))}
        if type(x) is list:
            return [self.node(v, depth + 1) for v in x]
        if type(x) is tuple:
            return {"tuple": [self.node(v, depth + 1) for v in x]}
        if isinstance(x, dict):
            return {"dict": [[self.node(k, depth + 1), self.node(v, depth + 1)] for k, v in x.items()]}
        raise TypeError(f"cannot store a {type(x).__name__}")


def _decode(header, payload: memoryview) -> tuple[dict, object]:
    if not isinstance(header, dict) or set(header) != {"meta", "tree", "arrays", "floats"}:
        raise FormatError("malformed header: not the expected keys")
    meta, descr = header["meta"], header["arrays"]
    if not isinstance(meta, dict) or not isinstance(descr, list):
        raise FormatError("malformed header: meta or arrays of the wrong type")
    arrays, offset = [], 0
    for d in descr:
        if not (isinstance(d, dict) and set(d) == {"dtype", "shape", "order"} and d["dtype"] in DTYPES
                and d["order"] in ("C", "F") and isinstance(d["shape"], list) and len(d["shape"]) <= 32
                and all(type(s) is int and s >= 0 for s in d["shape"])):
            raise FormatError(f"malformed array description {str(d)[:80]}")
        dt = np.dtype(d["dtype"])
        count = math.prod(d["shape"])
        size = count * dt.itemsize
        if offset + size > len(payload):
            raise FormatError("malformed content: the arrays are longer than the payload")
        flat = np.frombuffer(payload, dtype=dt, count=count, offset=offset) if count else np.empty(0, dt)
        if dt.kind == "b":      # any byte but 0 or 1 would make a bool that is neither
            flat = flat.view(np.uint8) != 0
        arrays.append(flat.reshape(d["shape"], order=d["order"]).astype(dt.newbyteorder("="), order="K"))
        offset += size
    if offset != len(payload):
        raise FormatError("malformed content: payload bytes that no array describes")
    fi = header["floats"]
    if fi is None:
        floats = None
    elif type(fi) is int and 0 <= fi < len(arrays) and arrays[fi].dtype == np.float64 and arrays[fi].ndim == 1:
        floats = arrays[fi]
    else:
        raise FormatError("malformed header: floats")
    return meta, _value(header["tree"], arrays, floats, set(), 0)


def _value(node, arrays: list, floats, used: set, depth: int):
    if depth > MAX_DEPTH:
        raise FormatError("malformed content: nested too deeply")
    if node is None or type(node) in (bool, str, int):
        return node
    if type(node) is list:
        return [_value(v, arrays, floats, used, depth + 1) for v in node]
    if type(node) is not dict or len(node) != 1:
        raise FormatError(f"malformed content: unexpected node {str(node)[:60]}")
    (tag, arg), = node.items()
    if tag == "tuple" and type(arg) is list:
        return tuple(_value(v, arrays, floats, used, depth + 1) for v in arg)
    if tag == "dict" and type(arg) is list:
        out = {}
        for item in arg:
            if type(item) is not list or len(item) != 2:
                raise FormatError("malformed content: a dict item is not a [key, value] pair")
            out[_value(item[0], arrays, floats, used, depth + 1)] = _value(item[1], arrays, floats, used, depth + 1)
        return out
    if type(arg) is not int or arg < 0:
        raise FormatError(f"malformed content: unexpected node {str(node)[:60]}")
    if tag == "float" and floats is not None and arg < len(floats):
        return float(floats[arg])
    if tag in ("ndarray", "numpy", "bytes") and arg < len(arrays):
        a = arrays[arg]
        if tag == "ndarray":    # a copy of its own (writable, native byte order), each time it is named
            if arg in used:
                return a.copy()
            used.add(arg)
            return a
        if tag == "numpy" and a.ndim == 0:
            return a[()]
        if tag == "bytes" and a.ndim == 1 and a.dtype == np.uint8:
            return a.tobytes()
    raise FormatError(f"malformed content: unexpected node {str(node)[:60]}")
