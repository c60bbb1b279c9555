"""A sparse world-frame voxel store without dicts: an open-addressing hash table of int64 voxel keys.

Integer voxel coordinates (each within +-2**20 voxels of the origin) pack into one non-negative int64
key. The store keeps per-slot arrays (heat, colour, time last observed, grid centre, running sum of the
observed points) in a power-of-two table
with linear probing: a lookup or an insertion of M keys is O(M) whatever the map's size (no sort, no
np.insert). Slots never move until the table grows or is pruned (`rebuild`), so a slot index is a
voxel's handle between two rebuilds.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from numpy.typing import NDArray

from .rows import put_rows, take_rows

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


_EMPTY = np.int64(-1)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)  # Fibonacci hashing: spreads neighbouring keys over the table


class VoxelStore:
    """Per-voxel heat, last-seen colour and time last observed in a hash table keyed by int64 voxel keys.

    Arrays are indexed by slot (capacity C): keys (C,) int64 (-1 = empty), heat (C,) float32 0..1,
    color (C, 3) uint8, last_seen (C,) float64 seconds (-inf = never, or seen to be empty), centres
    (C, 3) float32 metres (the grid cell's centre), and the running sum of the observed points' offsets
    from it (sum_x/y/z (C,) float32, count (C,) float32): `points(slots)` is each voxel's mean observed
    point -- on the surface the camera measured, not inside a table top as a grid centre can be. Empty
    slots hold heat 0. The table doubles when it is half full.
    """

    COUNT_CAP = 1024.0  # a voxel's sums halve past this many points: recent observations keep their say

    def __init__(self, voxel_size: float, capacity: int = 1 << 16) -> None:
        self.voxel_size = float(voxel_size)
        self._capacity0 = max(16, 1 << int(np.ceil(np.log2(max(capacity, 16)))))
        self.clear()

    def clear(self) -> None:
        # per-person heat (issue 24: several people), by person id: (C,) float32 each, slot-aligned like heat
        # (which is then the team's); empty for one person, whose heat is `heat` itself
        self.layers: dict[int, NDArray[np.float32]] = {}
        self._alloc(self._capacity0)
        self.n = 0
        self.epoch = 0  # counts rebuilds: slots remembered from an older epoch are stale

    def _alloc(self, capacity: int) -> None:
        self.bits = int(capacity).bit_length() - 1
        self.keys = np.full(capacity, _EMPTY, dtype=np.int64)
        self.heat = np.zeros(capacity, dtype=np.float32)
        self.color = np.zeros((capacity, 3), dtype=np.uint8)
        self.last_seen = np.full(capacity, -np.inf, dtype=np.float64)
        self.centres = np.zeros((capacity, 3), dtype=np.float32)
        self.sum_x = np.zeros(capacity, dtype=np.float32)
        self.sum_y = np.zeros(capacity, dtype=np.float32)
        self.sum_z = np.zeros(capacity, dtype=np.float32)
        self.count = np.zeros(capacity, dtype=np.float32)
        self.normal_sum = np.zeros((capacity, 3), dtype=np.float32)  # summed unit surface normals (world), 0: unknown
        self.layers = {pid: np.zeros(capacity, dtype=np.float32) for pid in self.layers}

    def layer(self, person: int) -> NDArray[np.float32]:
        """Person `person`'s heat (C,), created cold. Fetch it again after an integrate or a rebuild: they
        reallocate the arrays."""
        arr = self.layers.get(person)
        if arr is None:
            arr = self.layers[person] = np.zeros(self.capacity, dtype=np.float32)
        return arr

    def points(self, slots: NDArray) -> NDArray[np.float32]:
        """(N, 3) mean observed point of the voxels in `slots` (N,), metres (the grid centre where none was observed)."""
        slots = np.asarray(slots, dtype=np.intp)
        n = np.maximum(self.count[slots], np.float32(1.0))
        off = np.stack([self.sum_x[slots] / n, self.sum_y[slots] / n, self.sum_z[slots] / n], axis=1)
        return take_rows(self.centres, slots) + off

    NORMAL_CAP = 256.0  # a voxel's normal sum halves past this length: recent observations keep their say

    def add_normals(self, slots: NDArray, normals: NDArray, *, inverse: Optional[NDArray] = None) -> None:
        """Add unit normals (M, 3) (zero rows: unknown, they add nothing) to the voxels in `slots` (M,); or, with
        `inverse` (M,), to the voxels slots[inverse] (slots then unique, e.g. from np.unique's return_inverse)."""
        slots = np.asarray(slots, dtype=np.intp)
        nrm = np.asarray(normals, dtype=np.float32)
        if len(nrm) == 0:
            return
        if inverse is None:
            u, inv = np.unique(slots, return_inverse=True)  # sum per voxel first: touches only those rows
        else:
            u, inv = slots, np.asarray(inverse, dtype=np.intp)
        add = np.stack([np.bincount(inv, weights=nrm[:, k], minlength=len(u)) for k in range(3)], axis=1)
        s = take_rows(self.normal_sum, u) + add.astype(np.float32)  # u is unique: no sums lost
        put_rows(self.normal_sum, u, s)
        big = np.flatnonzero(np.einsum("ij,ij->i", s, s) > self.NORMAL_CAP**2)
        if len(big):
            put_rows(self.normal_sum, u[big], s[big] * np.float32(0.5))

    def normals(self, slots: NDArray) -> NDArray[np.float32]:
        """(N, 3) mean unit surface normal (world) of the voxels in `slots`; zeros where none was observed."""
        s = take_rows(self.normal_sum, np.asarray(slots, dtype=np.intp))
        n = np.linalg.norm(s, axis=1, keepdims=True)
        return np.where(n > 1e-6, s / np.maximum(n, 1e-6), 0.0).astype(np.float32)

    def __len__(self) -> int:
        return self.n

    @property
    def capacity(self) -> int:
        return len(self.keys)

    def _hash(self, keys: NDArray) -> NDArray[np.intp]:
        return ((keys.astype(np.uint64) * _GOLDEN) >> np.uint64(64 - self.bits)).astype(np.intp)

    def find(self, keys: NDArray) -> NDArray[np.intp]:
        """Slots of `keys` (M,) int64 in the store, -1 where absent."""
        keys = np.asarray(keys, dtype=np.int64).ravel()
        found = np.full(len(keys), -1, dtype=np.intp)
        todo = np.arange(len(keys))
        s = self._hash(keys)
        kk = keys
        mask = self.capacity - 1
        while len(todo):
            k = self.keys[s]
            hit = k == kk
            go = ~hit & (k != _EMPTY)
            found[todo[hit]] = s[hit]
            todo, s, kk = todo[go], (s[go] + 1) & mask, kk[go]
        return found

    def occupied(self) -> NDArray[np.intp]:
        """Slots of every voxel in the store (O(capacity): for exports, not per frame)."""
        return np.flatnonzero(self.keys != _EMPTY)

    def _insert_new(self, keys: NDArray) -> NDArray[np.intp]:
        """Insert unique keys (M,) that are not in the table (no growth check); returns their slots."""
        slots = np.full(len(keys), -1, dtype=np.intp)
        todo = np.arange(len(keys))
        s = self._hash(keys)
        kk = keys
        mask = self.capacity - 1
        while len(todo):
            free = self.keys[s] == _EMPTY
            fs, fk = s[free], kk[free]
            self.keys[fs] = fk  # where several claim one slot, one write wins; the others probe on
            won = np.zeros(len(todo), dtype=bool)
            won[np.flatnonzero(free)[self.keys[fs] == fk]] = True
            slots[todo[won]] = s[won]
            go = ~won
            todo, s, kk = todo[go], (s[go] + 1) & mask, kk[go]
        self.n += len(keys)
        return slots

    def rebuild(self, keep: NDArray[np.intp], capacity: Optional[int] = None) -> None:
        """Keep only the voxels in slots `keep`, re-hashed into a table of `capacity` (default: fits them at <= 1/2 load)."""
        keep = np.asarray(keep, dtype=np.intp)
        if capacity is None:
            capacity = self._capacity0
            while capacity < 2 * len(keep):
                capacity *= 2
        old = (self.keys[keep], self.heat[keep], self.color[keep], self.last_seen[keep], self.centres[keep],
               self.sum_x[keep], self.sum_y[keep], self.sum_z[keep], self.count[keep], self.normal_sum[keep])
        old_layers = {pid: arr[keep] for pid, arr in self.layers.items()}
        self.epoch += 1
        self._alloc(capacity)
        self.n = 0
        s = self._insert_new(old[0])
        (self.heat[s], self.color[s], self.last_seen[s], self.centres[s], self.sum_x[s], self.sum_y[s], self.sum_z[s],
         self.count[s], self.normal_sum[s]) = old[1:]
        for pid, vals in old_layers.items():
            self.layers[pid][s] = vals

    def integrate(self, keys: NDArray, color: NDArray, t: float, known: Optional[NDArray] = None,
                  xyz: Optional[tuple[NDArray, NDArray, NDArray]] = None) -> tuple[NDArray[np.intp], bool]:
        """Observe points with voxel `keys` (M,) (repeats allowed) and colours (M, 3) at time t.

        known: optional (M,) slots already known for some points (-1 = look it up), e.g. from the same pixel's
        key in an earlier frame. xyz: the points' (M,) x, y, z columns, metres, for the voxels' mean points.
        Inserts new voxels, refreshes colour (the last point of a voxel wins), adds the points to their voxels'
        sums and stamps last_seen. Returns ((M,) slot of each point, whether the table was rebuilt: older
        slots are stale).
        """
        keys = np.asarray(keys, dtype=np.int64)
        if known is None:
            idx = self.find(keys)
        else:
            idx = np.array(known, dtype=np.intp, copy=True)
            look = np.flatnonzero(idx < 0)
            if len(look):
                idx[look] = self.find(keys[look])
        missing = idx < 0
        grown = False
        if missing.any():
            new = np.unique(keys[missing])
            if 2 * (self.n + len(new)) > self.capacity:
                cap = self.capacity
                while 2 * (self.n + len(new)) > cap:
                    cap *= 2
                self.rebuild(self.occupied(), cap)
                grown = True
                idx = self.find(keys)
                missing = idx < 0
            ns = self._insert_new(new)
            self.heat[ns] = 0.0
            for arr in self.layers.values():
                arr[ns] = 0.0
            put_rows(self.centres, ns, keys_to_centres(new, self.voxel_size).astype(np.float32))
            self.sum_x[ns] = self.sum_y[ns] = self.sum_z[ns] = self.count[ns] = 0.0
            put_rows(self.normal_sum, ns, 0.0)
            idx[missing] = ns[np.searchsorted(new, keys[missing])]
        if xyz is not None and len(idx):
            # offsets from the cell centre, from the coordinates themselves (no gather of the centres)
            vs, inv, half = np.float32(self.voxel_size), np.float32(1.0 / self.voxel_size), np.float32(0.5 * self.voxel_size)
            col = np.stack(xyz).astype(np.float32, copy=False)  # (3, M): each step once over all three columns
            off = np.floor(col * inv)
            off += np.float32(0.5)
            off *= vs
            np.subtract(col, off, out=off)
            np.clip(off, -half, half, out=off)
            for acc, o in zip((self.sum_x, self.sum_y, self.sum_z), off):
                np.add.at(acc, idx, o)  # 1-D float32 add.at: numpy's fast path
            np.add.at(self.count, idx, np.ones(len(idx), dtype=np.float32))
            full = idx[self.count[idx] > self.COUNT_CAP]
            if len(full):
                full = np.unique(full)
                for acc in (self.sum_x, self.sum_y, self.sum_z, self.count):
                    acc[full] *= np.float32(0.5)
        put_rows(self.color, idx, color)
        self.last_seen[idx] = t
        return idx, grown
