"""Gradient slicing: cut the hot core of the map at any level and turn its 3D clusters into image ROIs."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ..types import ROI, Intrinsics
from .voxels import keys_to_coords, label_voxels


def roi_crop(color: NDArray, roi: ROI, *, masked: bool = False, fill: int = 0) -> NDArray[np.uint8]:
    """The colour crop (h, w, 3) uint8 of an ROI's box; with `masked`, pixels outside its mask are `fill`."""
    u0, v0, u1, v1 = roi.box
    crop = np.array(color[v0:v1, u0:u1], copy=True)
    if masked:
        crop[~roi.mask] = fill
    return crop


def slice_threshold(heat: NDArray, slice_percent: float) -> float:
    """Heat threshold of slice s%: (1 - s/100) * max heat (never below a tiny epsilon)."""
    if len(heat) == 0:
        return np.inf
    return max((1.0 - slice_percent / 100.0) * float(heat.max()), 1e-6)


@dataclass
class SliceView:
    """What one frame's slicing needs, prepared once per frame so `cut` is cheap to call many times.

    warm_*: the voxels with heat > 0 (keys, heat, mean observed points world). uv/z: their projection into the frame's
    camera. pix_*: current-frame pixels (full-res v, u) whose point lies in a warm voxel, with that
    voxel's index into warm_*. stride: the unprojection stride (each pixel stands for stride x stride).
    """

    warm_keys: NDArray[np.int64]
    warm_heat: NDArray[np.float32]
    warm_centres: NDArray[np.float32]
    uv: NDArray[np.float64]
    z: NDArray[np.float64]
    pix_v: NDArray[np.intp]
    pix_u: NDArray[np.intp]
    pix_warm: NDArray[np.intp]
    stride: int
    intrinsics: Intrinsics
    padding: int
    min_voxels: int
    current_weight: Optional[NDArray] = None  # (len(warm_heat),) envelope weight each warm voxel was heated with now

    def cut(self, slice_percent: float) -> list[ROI]:
        """ROIs of slice s%, ranked by total heat (hottest first)."""
        thr = slice_threshold(self.warm_heat, slice_percent)
        sel = np.flatnonzero(self.warm_heat >= thr)
        if len(sel) == 0:
            return []
        labels = label_voxels(keys_to_coords(self.warm_keys[sel]))
        n_lab = int(labels.max()) + 1
        heat = self.warm_heat[sel].astype(np.float64)
        totals = np.bincount(labels, weights=heat, minlength=n_lab)
        counts = np.bincount(labels, minlength=n_lab)
        cen = np.stack([np.bincount(labels, weights=heat * self.warm_centres[sel, k], minlength=n_lab) for k in range(3)], 1)
        cen /= np.maximum(totals, 1e-12)[:, None]
        # warm voxel -> cluster label (-1 outside the slice), for the pixel masks
        warm_lab = np.full(len(self.warm_heat), -1, dtype=np.intp)
        warm_lab[sel] = labels
        pix_lab = warm_lab[self.pix_warm] if len(self.pix_warm) else np.zeros(0, dtype=np.intp)
        W, H, s, pad = self.intrinsics.width, self.intrinsics.height, self.stride, self.padding
        uv, z = self.uv[sel], self.z[sel]
        attention = np.zeros(n_lab)
        if self.current_weight is not None:
            attention = np.bincount(labels, weights=self.current_weight[sel].astype(np.float64), minlength=n_lab)
        block_v, block_u = np.divmod(np.arange(s * s), s)
        # each cluster's projected voxels and its pixels, grouped by label once (not a full scan per cluster)
        front, front_at = _grouped(np.flatnonzero((z > 0) & np.isfinite(uv[:, 0])), labels, n_lab)
        pix, pix_at = _grouped(np.flatnonzero(pix_lab >= 0), pix_lab, n_lab)
        rois: list[ROI] = []
        for c in np.argsort(-totals, kind="stable"):
            if counts[c] < self.min_voxels:
                continue
            fc, pc = front[front_at[c]:front_at[c + 1]], pix[pix_at[c]:pix_at[c + 1]]
            if not len(fc) and not len(pc):
                continue
            pu, pv = self.pix_u[pc], self.pix_v[pc]
            lo_u, hi_u, lo_v, hi_v = _extent(uv[fc], pu, pv, s)
            u0, u1 = int(np.floor(lo_u)) - pad, int(np.ceil(hi_u)) + 1 + pad
            v0, v1 = int(np.floor(lo_v)) - pad, int(np.ceil(hi_v)) + 1 + pad
            u0, v0, u1, v1 = max(u0, 0), max(v0, 0), min(u1, W), min(v1, H)
            if u1 <= u0 or v1 <= v0:
                continue  # the cluster is outside this camera's view
            mask = np.zeros((v1 - v0, u1 - u0), dtype=bool)
            # each sampled pixel stands for the s x s block it starts: all blocks' pixels in one assignment
            vv = ((pv - v0)[:, None] + block_v).ravel()
            uu = ((pu - u0)[:, None] + block_u).ravel()
            ok = (vv >= 0) & (vv < mask.shape[0]) & (uu >= 0) & (uu < mask.shape[1])
            mask[vv[ok], uu[ok]] = True
            rois.append(ROI((u0, v0, u1, v1), mask, cen[c].astype(np.float64), float(totals[c]), int(counts[c]),
                            float(slice_percent), rank=len(rois), attention=float(attention[c])))
        return rois


def _extent(uv: NDArray, pu: NDArray, pv: NDArray, s: int) -> tuple[float, float, float, float]:
    """(u min, u max, v min, v max) over projected voxels uv (K, 2) and sampled pixels (pu, pv), each pixel standing
    for its s x s block; at least one of the two is non-empty."""
    us = ([float(uv[:, 0].min()), float(uv[:, 0].max())] if len(uv) else []) + \
         ([float(pu.min()), float(pu.max() + s - 1)] if len(pu) else [])
    vs = ([float(uv[:, 1].min()), float(uv[:, 1].max())] if len(uv) else []) + \
         ([float(pv.min()), float(pv.max() + s - 1)] if len(pv) else [])
    return min(us), max(us), min(vs), max(vs)


def _grouped(idx: NDArray[np.intp], labels: NDArray[np.intp], n_lab: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """(idx sorted by labels[idx], bounds): group c's members are out[bounds[c]:bounds[c + 1]]."""
    lab = labels[idx]
    order = np.argsort(lab, kind="stable")
    return idx[order], np.searchsorted(lab[order], np.arange(n_lab + 1))


def attended(rois: list[ROI]) -> Optional[ROI]:
    """The ROI the subject attends now: the cluster that takes the most of this frame's heating (a hotter cluster
    left from an earlier look is memory, not the current object); the hottest when nothing heats now; None for
    no ROI."""
    if not rois:
        return None
    return max(rois, key=lambda r: (r.attention, -r.rank))


class CutOnRead(Mapping):
    """{person id: their ROIs at one slice level}, each cut from that person's SliceView (a snapshot of the frame
    it was built in) when first read, then kept. A frame's result carries every person's ROIs; most frames nobody
    reads them (the OOI stage does when it submits a slice search), and a cut costs about 0.4 ms a person."""

    def __init__(self, views: Mapping[int, Optional[SliceView]], slice_percent: float) -> None:
        self._views, self._level, self._cut = dict(views), float(slice_percent), {}

    def __getitem__(self, person: int) -> list[ROI]:
        rois = self._cut.get(person)
        if rois is None:
            view = self._views[person]  # KeyError for a person with no layer, as a dict
            rois = self._cut[person] = [] if view is None else view.cut(self._level)
        return rois

    def __iter__(self) -> Iterator[int]:
        return iter(self._views)

    def __len__(self) -> int:
        return len(self._views)

    def __repr__(self) -> str:
        return f"CutOnRead({dict(self)!r})"
