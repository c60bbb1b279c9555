"""A sparse world-frame voxel store without dicts: sorted int64 keys with parallel per-voxel arrays.

Integer voxel coordinates (each within +-2**20 voxels of the origin) pack into one int64 key; the keys
are kept sorted so that lookups are one np.searchsorted and insertions one np.insert.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

_BITS = 21
_OFF = 1 << (_BITS - 1)
_MASK = (1 << _BITS) - 1
# 13 of the 26 neighbour offsets (the other 13 are their negatives), as key deltas
_HALF_OFFSETS = np.array(
    [(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1) if (dx, dy, dz) > (0, 0, 0)], dtype=np.int64
)


def coords_to_keys(coords: NDArray) -> NDArray[np.int64]:
    """(N, 3) integer voxel coordinates -> (N,) int64 keys (order-preserving in x, then y, then z)."""
    c = np.asarray(coords, dtype=np.int64).reshape(-1, 3) + _OFF
    return (c[:, 0] << (2 * _BITS)) | (c[:, 1] << _BITS) | c[:, 2]


def keys_to_coords(keys: NDArray) -> NDArray[np.int64]:
    """Inverse of coords_to_keys: (N,) keys -> (N, 3) int64 coordinates."""
    k = np.asarray(keys, dtype=np.int64)
    return np.stack([(k >> (2 * _BITS)) & _MASK, (k >> _BITS) & _MASK, k & _MASK], axis=1) - _OFF


def point_keys(points: NDArray, voxel_size: float) -> NDArray[np.int64]:
    """(N, 3) metres -> (N,) keys of the voxels of edge `voxel_size` holding them."""
    c = np.floor(np.asarray(points, dtype=np.float64).reshape(-1, 3) / voxel_size).astype(np.int64)
    np.clip(c, -_OFF, _OFF - 1, out=c)
    return coords_to_keys(c)


def column_keys(x: NDArray, y: NDArray, z: NDArray, voxel_size: float) -> NDArray[np.int64]:
    """point_keys for points given as three (N,) coordinate columns (faster than an (N, 3) array)."""
    inv = np.float32(1.0 / voxel_size)
    key = np.zeros(len(x), dtype=np.int64)
    for c, shift in ((x, 2 * _BITS), (y, _BITS), (z, 0)):
        ic = np.floor(c * inv).astype(np.int64)
        np.clip(ic, -_OFF, _OFF - 1, out=ic)
        ic += _OFF
        key |= ic << shift
    return key


def keys_to_centres(keys: NDArray, voxel_size: float) -> NDArray[np.float64]:
    """(N,) keys -> (N, 3) voxel centres, metres."""
    return (keys_to_coords(keys) + 0.5) * voxel_size


def label_voxels(coords: NDArray) -> NDArray[np.intp]:
    """26-connected components of a voxel set: (N, 3) integer coords -> (N,) labels 0..C-1.

    Union-find in bulk: edges from 13 neighbour offsets via searchsorted, then alternate hooking roots
    (np.minimum.at) and pointer jumping until every edge joins equal labels.
    """
    keys = coords_to_keys(coords)
    n = len(keys)
    if n == 0:
        return np.zeros(0, dtype=np.intp)
    order = np.argsort(keys, kind="stable")
    sk = keys[order]
    deltas = (_HALF_OFFSETS[:, 0] << (2 * _BITS)) + (_HALF_OFFSETS[:, 1] << _BITS) + _HALF_OFFSETS[:, 2]
    nb = sk[None, :] + deltas[:, None]  # (13, n)
    pos = np.searchsorted(sk, nb)
    pos_c = np.minimum(pos, n - 1)
    hit = sk[pos_c] == nb
    a = np.broadcast_to(np.arange(n), nb.shape)[hit]
    b = pos_c[hit]
    lab = np.arange(n)
    while len(a):
        la, lb = lab[a], lab[b]
        diff = la != lb
        if not diff.any():
            break
        a, b, la, lb = a[diff], b[diff], la[diff], lb[diff]
        np.minimum.at(lab, np.maximum(la, lb), np.minimum(la, lb))
        while True:
            nxt = lab[lab]
            if np.array_equal(nxt, lab):
                break
            lab = nxt
    _, labels_sorted = np.unique(lab, return_inverse=True)
    out = np.empty(n, dtype=np.intp)
    out[order] = labels_sorted
    return out


class VoxelStore:
    """Per-voxel heat, last-seen colour, point count and time last observed, keyed by sorted int64 keys."""

    def __init__(self, voxel_size: float) -> None:
        self.voxel_size = float(voxel_size)
        self.clear()

    def clear(self) -> None:
        self.keys = np.zeros(0, dtype=np.int64)
        self.heat = np.zeros(0, dtype=np.float32)
        self.color = np.zeros((0, 3), dtype=np.uint8)
        self.count = np.zeros(0, dtype=np.int32)
        self.last_seen = np.zeros(0, dtype=np.float64)
        self.centres = np.zeros((0, 3), dtype=np.float32)

    def __len__(self) -> int:
        return len(self.keys)

    def find(self, keys: NDArray) -> NDArray[np.intp]:
        """Indices of `keys` in the store, -1 where absent."""
        n = len(self.keys)
        if n == 0:
            return np.full(len(keys), -1, dtype=np.intp)
        pos = np.searchsorted(self.keys, keys)
        pc = np.minimum(pos, n - 1)
        return np.where(self.keys[pc] == keys, pc, -1)

    def integrate(self, keys: NDArray, color: NDArray, count: NDArray, t: float) -> NDArray[np.intp]:
        """Observe unique sorted `keys` (M,) with colours (M, 3) and point counts (M,) at time t.

        Inserts new voxels, refreshes colour and count, stamps last_seen; returns their (M,) indices.
        """
        idx = self.find(keys)
        missing = idx < 0
        if missing.any():
            new = keys[missing]
            at = np.searchsorted(self.keys, new)
            self.keys = np.insert(self.keys, at, new)
            self.heat = np.insert(self.heat, at, np.float32(0))
            self.color = np.insert(self.color, at, 0, axis=0)
            self.count = np.insert(self.count, at, 0)
            self.last_seen = np.insert(self.last_seen, at, t)
            self.centres = np.insert(self.centres, at, keys_to_centres(new, self.voxel_size).astype(np.float32), axis=0)
            idx = np.searchsorted(self.keys, keys)
        self.color[idx] = color
        self.count[idx] = np.minimum(self.count[idx].astype(np.int64) + count, np.iinfo(np.int32).max)
        self.last_seen[idx] = t
        return idx

    def keep(self, mask: NDArray) -> None:
        """Drop every voxel where mask is False."""
        for name in ("keys", "heat", "color", "count", "last_seen", "centres"):
            setattr(self, name, getattr(self, name)[mask])
