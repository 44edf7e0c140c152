"""Binary snapshot encoding for the viewer (and derived fields).

Layout: uint32 LE header length L | L bytes UTF-8 JSON header | zero padding to a multiple of 4 |
little-endian float32 arrays at ``offset`` (relative to the start of the data block).
"""

from __future__ import annotations

import json
import math
import struct

import numpy as np

DERIVED = ("velocity_magnitude", "von_mises")


def von_mises(S: np.ndarray) -> np.ndarray:
    """sqrt(3 J2) of the deviatoric stress S (N, d, d).

    2D (plane strain): S_zz = -(S_xx + S_yy).  1D (uniaxial strain): S_yy = S_zz = -S_xx / 2.
    """
    S = np.asarray(S, dtype=np.float64)
    d = S.shape[-1]
    if d == 1:
        sxx = S[:, 0, 0]
        return 1.5 * np.abs(sxx)
    if d == 2:
        sxx, syy, sxy = S[:, 0, 0], S[:, 1, 1], 0.5 * (S[:, 0, 1] + S[:, 1, 0])
        szz = -(sxx + syy)
        j2 = 0.5 * (sxx**2 + syy**2 + szz**2) + sxy**2
    else:
        j2 = 0.5 * np.einsum("nij,nij->n", S, S)
    return np.sqrt(3.0 * np.maximum(j2, 0.0))


def needed_raw(fields: list[str]) -> list[str]:
    raw = []
    for f in fields:
        if f == "velocity_magnitude":
            raw.append("velocity")
        elif f == "von_mises":
            raw.append("deviatoric_stress")
        else:
            raw.append(f)
    return list(dict.fromkeys(raw))


def derive(data: dict[str, np.ndarray], fields: list[str]) -> dict[str, np.ndarray]:
    out = {}
    for f in fields:
        if f == "velocity_magnitude":
            v = np.asarray(data["velocity"], dtype=np.float64)
            out[f] = np.sqrt((v.reshape(v.shape[0], -1) ** 2).sum(axis=1))
        elif f == "von_mises":
            out[f] = von_mises(data["deviatoric_stress"])
        else:
            out[f] = data[f]
    return out


def _finite_minmax(a: np.ndarray):
    if a.size == 0:
        return None, None
    fin = a[np.isfinite(a)]
    if fin.size == 0:
        return None, None
    return float(fin.min()), float(fin.max())


def encode(arrays: dict[str, np.ndarray], *, n_total: int, dim: int, time: float, step: int, stride: int) -> bytes:
    blobs, meta, off = [], [], 0
    n = None
    for name, a in arrays.items():
        a = np.ascontiguousarray(a, dtype="<f4")
        n = a.shape[0] if n is None else n
        b = a.tobytes()
        lo, hi = _finite_minmax(a)
        meta.append({"name": name, "shape": list(a.shape), "dtype": "float32", "offset": off, "nbytes": len(b),
                     "min": lo, "max": hi})
        blobs.append(b)
        off += len(b)  # float32 arrays keep every offset a multiple of 4
    header = {"n": int(n or 0), "n_total": int(n_total), "dim": int(dim),
              "time": float(time) if math.isfinite(time) else None, "step": int(step), "stride": int(stride),
              "fields": meta}
    hb = json.dumps(header, separators=(",", ":")).encode()
    pad = (-(4 + len(hb))) % 4
    return struct.pack("<I", len(hb)) + hb + b"\0" * pad + b"".join(blobs)


def decode(buf: bytes) -> tuple[dict, dict[str, np.ndarray]]:
    """Inverse of :func:`encode` (used by tests and the Python client)."""
    (L,) = struct.unpack_from("<I", buf, 0)
    header = json.loads(buf[4:4 + L].decode())
    start = 4 + L + ((-(4 + L)) % 4)
    out = {}
    for f in header["fields"]:
        a = np.frombuffer(buf, dtype="<f4", count=f["nbytes"] // 4, offset=start + f["offset"])
        out[f["name"]] = a.reshape(f["shape"])
    return header, out
