"""Saliency metrics of an attention map against fixations, with the MIT/Tübingen benchmark definitions of
`pysaliency` (Kümmerer et al.).

    scores = saliency_scores(smap, xs, ys, density)   # AUC_Judd, AUC_Borji, NSS, CC, KL, SIM

smap and density are (H, W) maps of one image; xs, ys the fixated pixels (column, row) on it; density the empirical
fixation density (the fixations blurred, `fixation_density`). NSS, CC, KL (pysaliency's MIT_KLDiv: KL of the
density from the map, the benchmark's regularisation) and SIM are pysaliency.metrics' own functions, and AUC-Borji is
pysaliency.roc.general_rocs_per_positive (the AUC with every pixel of the image as a negative: Borji's uniformly
sampled negatives in expectation, without the sampling noise). AUC-Judd is written here, step for step as
pysaliency's general_roc(judd=1) over its AUC_Judd's unfixated negatives and 1e-7 seeded jitter, because that
function calls np.trapz, which NumPy 2.x (installed here) no longer has.
"""

from __future__ import annotations

import warnings
from functools import lru_cache
from typing import Optional, Sequence

import numpy as np
from numpy.typing import NDArray

METRICS = ("AUC_Judd", "AUC_Borji", "NSS", "CC", "KL", "SIM")
HIGHER_IS_BETTER = {"AUC_Judd": True, "AUC_Borji": True, "NSS": True, "CC": True, "KL": False, "SIM": True}
JITTER = 1e-7  # pysaliency's AUC_Judd noise_size: breaks ties between equal saliency values
JITTER_SEED = 42  # ... and its random_seed


@lru_cache(maxsize=1)
def _import():
    """pysaliency, imported once, late (it pulls in numba and scipy). It imports pkg_resources, which warns that it
    is deprecated (setuptools' UserWarning): a third party's import-time warning, silenced here only."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="pkg_resources is deprecated", category=UserWarning)
        warnings.filterwarnings("ignore", category=DeprecationWarning, module="pkg_resources")
        import pysaliency
        import pysaliency.metrics
        import pysaliency.roc
    return pysaliency


def _pysaliency():
    """(pysaliency.metrics, pysaliency.roc.general_rocs_per_positive)."""
    ps = _import()
    return ps.metrics, ps.roc.general_rocs_per_positive


def _check(smap: NDArray, xs, ys) -> tuple[NDArray, NDArray, NDArray]:
    smap = np.asarray(smap, dtype=np.float64)
    if smap.ndim != 2:
        raise ValueError(f"a saliency map is (H, W), got shape {smap.shape}")
    xs, ys = np.asarray(xs, dtype=np.int64).ravel(), np.asarray(ys, dtype=np.int64).ravel()
    if len(xs) != len(ys):
        raise ValueError(f"xs and ys differ in length: {len(xs)} and {len(ys)}")
    H, W = smap.shape
    if len(xs) and (xs.min() < 0 or ys.min() < 0 or xs.max() >= W or ys.max() >= H):
        raise ValueError(f"fixations outside the {W}x{H} map")
    return smap, xs, ys


def auc_judd(smap: NDArray, xs, ys, *, jitter: bool = True) -> Optional[float]:
    """AUC-Judd (MIT benchmark; pysaliency AUC_Judd): thresholds at the fixated values; hit rate = share of the
    fixations at or above, false-positive rate = share of the unfixated pixels at or above; area by trapezoids
    from (0, 0) to (1, 1). None without fixations."""
    smap, xs, ys = _check(smap, xs, ys)
    if not len(xs):
        return None
    if jitter:
        smap = smap + JITTER * np.random.default_rng(JITTER_SEED).random(smap.shape)
    pos = smap[ys, xs]
    fixated = np.zeros(smap.shape, dtype=bool)
    fixated[ys, xs] = True
    neg = smap[~fixated]
    if not len(neg):
        return None
    # general_roc(judd=1): thresholds = max + 1, every positive, min(min pos, min neg), high to low
    thr = np.sort(np.concatenate([[max(pos.max(), neg.max()) + 1], pos, [min(pos.min(), neg.min())]]))[::-1]
    ps, ns = np.sort(pos), np.sort(neg)
    tp = (len(ps) - np.searchsorted(ps, thr, side="left")) / len(ps)  # share >= threshold
    fp = (len(ns) - np.searchsorted(ns, thr, side="left")) / len(ns)
    return float(np.trapezoid(np.concatenate([[0.0], tp]), np.concatenate([[0.0], fp])))


def auc_borji(smap: NDArray, xs, ys) -> Optional[float]:
    """AUC with every pixel as a negative (pysaliency's AUC, nonfixations='uniform'): the mean over the fixations of
    the share of pixels below the fixated value (ties count half). None without fixations."""
    smap, xs, ys = _check(smap, xs, ys)
    if not len(xs):
        return None
    _, rocs = _pysaliency()
    return float(np.mean(rocs(smap[ys, xs], smap.ravel())))


def nss(smap: NDArray, xs, ys) -> Optional[float]:
    """Normalised scanpath saliency (pysaliency.metrics.NSS): the map standardised, averaged over the fixations."""
    smap, xs, ys = _check(smap, xs, ys)
    if not len(xs):
        return None
    m, _ = _pysaliency()
    return float(np.mean(m.NSS(smap, xs, ys)))


def saliency_scores(smap: NDArray, xs, ys, density: NDArray) -> dict:
    """Every metric of METRICS for one map against one image's fixations (xs, ys) and fixation density; the
    location metrics are None without fixations."""
    smap, xs, ys = _check(smap, xs, ys)
    density = np.asarray(density, dtype=np.float64)
    if density.shape != smap.shape:
        raise ValueError(f"saliency map {smap.shape} and fixation density {density.shape} differ in shape")
    m, _ = _pysaliency()
    return {"AUC_Judd": auc_judd(smap, xs, ys), "AUC_Borji": auc_borji(smap, xs, ys), "NSS": nss(smap, xs, ys),
            "CC": float(m.CC(smap, density)), "KL": kl(smap, density), "SIM": float(m.SIM(smap, density))}


def kl(smap: NDArray, density: NDArray) -> float:
    """KL divergence of the density from the map, both normalised (pysaliency.metrics.MIT_KLDiv: the benchmark's
    eps = 2.2204e-16 regularisation). MIT_KLDiv first takes the log of both densities, zeros included, which it
    does not use with that regularisation: NumPy's divide-by-zero warning there is silenced."""
    m, _ = _pysaliency()
    with np.errstate(divide="ignore"):
        return float(m.MIT_KLDiv(np.asarray(smap, dtype=np.float64), np.asarray(density, dtype=np.float64)))


def distribution_scores(pred: Sequence[float], true: Sequence[float]) -> dict:
    """CC, KL and SIM between two distributions over the same items (e.g. heat per instance against the true
    attention per instance), with pysaliency.metrics' definitions (they take any shape)."""
    m, _ = _pysaliency()
    p, t = np.asarray(pred, dtype=np.float64), np.asarray(true, dtype=np.float64)
    if p.shape != t.shape or p.ndim != 1 or len(p) < 2:
        raise ValueError(f"two 1-D distributions over the same >= 2 items are needed, got {p.shape} and {t.shape}")
    return {"CC": float(m.CC(p, t)), "KL": kl(p, t), "SIM": float(m.SIM(p, t))}


def fixation_density(shape: tuple[int, int], xs, ys, sigma) -> NDArray[np.float64]:
    """(H, W) the fixations (xs, ys: float pixel columns and rows) each blurred by an isotropic Gaussian of its own
    `sigma` (pixels; one figure or one per fixation), summed and normalised to sum 1 (all zeros without fixations)."""
    H, W = shape
    xs, ys = np.asarray(xs, dtype=np.float64).ravel(), np.asarray(ys, dtype=np.float64).ravel()
    out = np.zeros((H, W), dtype=np.float64)
    if not len(xs):
        return out
    s = np.broadcast_to(np.maximum(np.asarray(sigma, dtype=np.float64), 0.5), xs.shape)
    gx = np.exp(-0.5 * ((np.arange(W)[None, :] - xs[:, None]) / s[:, None]) ** 2)  # (N, W)
    gy = np.exp(-0.5 * ((np.arange(H)[None, :] - ys[:, None]) / s[:, None]) ** 2)  # (N, H)
    out = np.einsum("nh,nw->hw", gy, gx)  # separable: each fixation's Gaussian is gy (outer) gx
    total = out.sum()
    return out / total if total > 0 else out


def centre_prior(shape: tuple[int, int], *, width: float = 0.5) -> NDArray[np.float64]:
    """(H, W) the centre-bias baseline that needs no tracking: pysaliency's GaussianSaliencyMapModel, a Gaussian at
    the image centre whose sigma is `width` of the image's width across and of its height down."""
    model = _import().GaussianSaliencyMapModel(width=width, caching=False)
    return np.asarray(model.saliency_map(np.zeros((*shape, 3))), dtype=np.float64)
