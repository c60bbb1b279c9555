"""Helmet pose from a ball constellation: label the balls against the model, rigid-fit, score.

The yellow balls of the thesis helmet (four round the brim, one on the crown) are four-fold
symmetric about the head's up axis, so their shape alone fixes the pose only up to 90° turns and
mirror images. What breaks the tie: the blue face ball when it shows; when it does not, the
negative evidence that a hypothesis putting it plainly in view, where the detector looked and saw
nothing blue, is wrong (evidence.py); which balls *can* be seen from the camera (a ball whose
outward side faces away is hidden); the head being roughly upright; and the previous pose. Every
assignment of observed yellow balls to model yellow balls is enumerated (at most 5!/0! = 120),
pruned by ball-to-ball distances, fitted in one batched Kabsch, and scored.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ..geometry import rotation_angle
from .evidence import SearchedArea, Torso, outward_cos, ray_clearance


@dataclass(frozen=True)
class HelmetModel:
    """Marker balls in the head frame, split by colour."""

    names: tuple[str, ...]
    colors: tuple[str, ...]
    points: NDArray[np.float64]  # (M, 3) ball centres in the head frame, metres

    @property
    def yellow(self) -> NDArray[np.intp]:
        return np.array([i for i, c in enumerate(self.colors) if c == "yellow"], dtype=np.intp)

    @property
    def blue(self) -> NDArray[np.intp]:
        return np.array([i for i, c in enumerate(self.colors) if c == "blue"], dtype=np.intp)

    @staticmethod
    def from_config(balls: list) -> "HelmetModel":
        """From config.tracker.balls (HelmetBall objects or plain dicts)."""
        get = (lambda b, k: b[k]) if balls and isinstance(balls[0], dict) else getattr
        return HelmetModel(
            names=tuple(get(b, "name") for b in balls),
            colors=tuple(get(b, "color") for b in balls),
            points=np.array([get(b, "position") for b in balls], dtype=np.float64).reshape(-1, 3),
        )


@dataclass
class Hypothesis:
    """One labelling of the observed balls and its rigid fit."""

    R: NDArray[np.float64]  # (3, 3) head -> camera rotation
    t: NDArray[np.float64]  # (3,) head centre in the camera frame, metres
    labels: NDArray[np.intp]  # (N,) model index per observed ball (yellow rows first, then blue); -1 = outlier
    rms: float  # fit residual, metres
    cost: float  # total score (lower is better)
    terms: dict[str, float] = field(default_factory=dict)

    @property
    def T(self) -> NDArray[np.float64]:
        T = np.eye(4)
        T[:3, :3] = self.R
        T[:3, 3] = self.t
        return T


@dataclass
class FitResult:
    """Best hypothesis and how much better it is than the best *different* pose."""

    best: Optional[Hypothesis]
    margin: float  # cost gap to the best hypothesis whose rotation differs by > 30° (inf when none)
    reason: str = ""  # why there is no hypothesis
    candidates: int = 0  # labellings that survived the distance pruning
    ranked: list[Hypothesis] = field(default_factory=list)  # the best few, best first (best included)


@dataclass(frozen=True)
class FitWeights:
    """Scale of each scoring term (a term costs 1 at its scale)."""

    sigma_fit: float = 0.006  # metres: typical ball-centre error
    visible_missed: float = 2.5  # cost of a yellow ball predicted plainly visible but missing
    blue_missed: float = 8.0  # cost of the blue ball predicted plainly visible but missing (needs a SearchedArea)
    hidden_seen: float = 8.0  # cost of a found ball that would face away from the camera
    dropped: float = 6.0  # cost of declaring one observed ball an outlier
    prior_sigma_deg: float = 12.0  # rotation distance to the predicted pose that costs 1/2 * 1^2
    visible_cos: float = -0.45  # plainly visible: outward side (from the shell centre) at most this far past profile
    visible_clearance: float = 0.01  # metres the camera ray to a plainly visible ball clears the shell by
    hidden_cos: float = -0.25  # this much away from the camera: cannot be seen
    body_turned: float = 6.0  # cost of a head turned on the neck further than max_neck_deg from a broad torso
    body_broad: float = 0.45  # metres: a torso at least this wide is seen front- or back-on (its surface = the shoulder line)
    max_neck_deg: float = 60.0  # largest turn of the head on the body that costs nothing
    evidence_window: float = 21.0  # negative evidence is weighed for hypotheses this close to the best (over its largest total, 20.5)


def batched_kabsch(model: NDArray, observed: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Rigid fits observed ≈ R_k @ model_k + t_k for K labellings at once.

    model: (K, N, 3) model points per labelling; observed: (N, 3). Returns ((K, 3, 3) R,
    (K, 3) t, (K,) rms residual).
    """
    mc = model.mean(axis=1, keepdims=True)
    oc = observed.mean(axis=0, keepdims=True)
    H = np.einsum("kni,nj->kij", model - mc, observed - oc)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.einsum("kji,kjl->kil", Vt, np.transpose(U, (0, 2, 1)))))
    d[d == 0] = 1.0
    D = np.zeros((len(model), 3, 3))
    D[:, 0, 0] = 1.0
    D[:, 1, 1] = 1.0
    D[:, 2, 2] = d
    R = np.transpose(Vt, (0, 2, 1)) @ D @ np.transpose(U, (0, 2, 1))
    t = oc[0] - np.einsum("kij,kj->ki", R, mc[:, 0])
    res = observed[None] - (np.einsum("kij,knj->kni", R, model) + t[:, None])
    rms = np.sqrt((res**2).sum(-1).mean(-1))
    return R, t, rms


@lru_cache(maxsize=64)
def _permutations(n_model: int, n_obs: int) -> NDArray[np.intp]:
    return np.array(list(itertools.permutations(range(n_model), n_obs)), dtype=np.intp).reshape(-1, n_obs)


def _pairwise(p: NDArray) -> NDArray:
    return np.linalg.norm(p[:, None] - p[None], axis=-1)


def fit_constellation(
    model: HelmetModel,
    yellow: NDArray,
    blue: Optional[NDArray] = None,
    *,
    prior_R: Optional[NDArray] = None,
    spacing_tolerance: float = 0.03,
    max_tilt_deg: float = 75.0,
    up_camera: NDArray = np.array([0.0, -1.0, 0.0]),
    weights: FitWeights = FitWeights(),
    n_ranked: int = 6,
    searched: Optional[SearchedArea] = None,
    shell_centre: NDArray = np.array([0.0, 0.0, 0.04]),
    shell_radius: float = 0.14,
    torso: Optional[Torso] = None,
) -> FitResult:
    """Label and fit the observed ball centres to the helmet model.

    yellow: (N, 3) yellow ball centres in the camera frame, metres; blue: (3,) the blue ball
    centre or None. prior_R: (3, 3) predicted head rotation (previous filtered pose) or None.
    The head must be within max_tilt_deg of upright (head z against `up_camera`).
    searched: where this frame was searched for each colour (evidence.SearchedArea): a ball a
    hypothesis puts plainly in view (outside the helmet shell, a sphere of `shell_radius` round
    `shell_centre` in the head frame) but which is missing there costs the hypothesis. Without it,
    yellow counts as searched everywhere and a missing blue ball is no evidence.
    torso: the torso under the head (evidence.find_torso) or None: when it is broad (seen
    front/back-on, so its visible surface is the shoulder line), a hypothesis whose head is turned
    on the neck further than max_neck_deg from the body's heading (either way round) costs. With
    the blue ball's absence, this tells the back of a head bent forward from the same head turned
    90° and rolled, which hide the blue ball alike.
    Returns the best hypothesis (labels: model index per row of [yellow; blue]) and the cost
    margin to the best hypothesis with a clearly different rotation.
    """
    yellow = np.asarray(yellow, dtype=np.float64).reshape(-1, 3)
    has_blue = blue is not None and len(model.blue) > 0
    obs = np.vstack([yellow, np.asarray(blue, dtype=np.float64).reshape(1, 3)]) if has_blue else yellow
    if len(obs) < 3:
        return FitResult(None, 0.0, reason="one ball" if len(obs) <= 1 else "two balls")
    hyps = _labelled_fits(model, obs, len(yellow), has_blue, spacing_tolerance)
    if hyps is None:
        return FitResult(None, 0.0, reason="ball spacing matches no part of the helmet model")
    up = np.asarray(up_camera, dtype=np.float64)
    cost, terms = _fit_cost(model, hyps, up, weights, prior_R, max_tilt_deg, shell_centre, shell_radius, torso)
    # Negative evidence: balls a hypothesis puts plainly in view that the frame shows absent. Only
    # for hypotheses near the best so far (it only adds cost: leaving it off a far one can only
    # lower the margin, never make a wrong pose win).
    near = cost <= np.min(cost) + weights.evidence_window
    visible_missed, blue_missed = _missing_balls(model, hyps, terms.pop("seen"), near, weights, searched,
                                                 shell_centre, shell_radius)
    cost = cost + weights.visible_missed * visible_missed + weights.blue_missed * blue_missed
    terms = {"visible_missed": visible_missed, "blue_missed": blue_missed, **terms}
    return _ranked_result(hyps, cost, terms, n_ranked)


@dataclass
class _Fits:
    """Every labelled rigid fit of one frame's balls: K hypotheses."""

    R: NDArray  # (K, 3, 3) head rotation in the camera frame
    t: NDArray  # (K, 3) head centre in the camera frame
    rms: NDArray  # (K,) fit residual, metres
    labels: NDArray  # (K, n_obs) model ball index per observation (-1: dropped as an outlier)
    drop: NDArray  # (K,) observations dropped


def _labelled_fits(model: HelmetModel, obs: NDArray, n_y: int, has_blue: bool, spacing_tolerance: float) -> Optional[_Fits]:
    """Fit every labelling of the observations (yellow rows first, then blue) whose ball-to-ball distances match
    the model within `spacing_tolerance`; None when none does."""
    ymodel, bmodel = model.yellow, model.blue
    n_obs = len(obs)
    # Subsets of the yellow observations to explain (all, or all but one outlier when there are
    # enough left to fit), and the model balls they may be.
    subsets: list[tuple[int, ...]] = [tuple(range(n_y))]
    if n_y + has_blue >= 4:
        subsets += [tuple(i for i in range(n_y) if i != drop) for drop in range(n_y)]

    D_obs = _pairwise(obs)
    D_mod = _pairwise(model.points)
    Rs, ts, rmss, label_rows, drops = [], [], [], [], []
    for sub in subsets:
        k = len(sub)
        if k > len(ymodel) or k + has_blue < 3:
            continue
        perms = ymodel[_permutations(len(ymodel), k)]  # (P, k) model indices
        if has_blue:
            perms = np.hstack([perms, np.full((len(perms), 1), bmodel[0])])
        rows = np.array(list(sub) + ([n_y] if has_blue else []), dtype=np.intp)
        d_o = D_obs[np.ix_(rows, rows)]
        d_m = D_mod[perms[:, :, None], perms[:, None, :]]
        ok = np.abs(d_m - d_o[None]).max(axis=(1, 2)) <= spacing_tolerance
        perms = perms[ok]
        if not len(perms):
            continue
        R, t, rms = batched_kabsch(model.points[perms], obs[rows])
        labels = np.full((len(perms), n_obs), -1, dtype=np.intp)
        labels[:, rows] = perms
        Rs.append(R)
        ts.append(t)
        rmss.append(rms)
        label_rows.append(labels)
        drops.append(np.full(len(perms), n_y - k))
    if not Rs:
        return None
    return _Fits(np.concatenate(Rs), np.concatenate(ts), np.concatenate(rmss), np.concatenate(label_rows),
                 np.concatenate(drops))


def _fit_cost(model: HelmetModel, h: _Fits, up: NDArray, weights: FitWeights, prior_R: Optional[NDArray],
              max_tilt_deg: float, shell_centre: NDArray, shell_radius: float,
              torso: Optional[Torso]) -> tuple[NDArray, dict[str, NDArray]]:
    """(K,) cost of each hypothesis from its fit, the balls it sees that should be hidden, the neck turn against
    the torso and the prior rotation (inf where the head is not upright), and its terms (+ "seen": (K, M) the model
    balls each hypothesis labels)."""
    R, t, labels = h.R, h.t, h.labels
    K, M = len(R), len(model.points)
    # Upright: the head's z axis in the camera frame against the camera's up.
    tilt_cos = np.einsum("ki,i->k", R[:, :, 2], up)
    upright = tilt_cos >= np.cos(np.radians(max_tilt_deg))
    seen = np.zeros((K, M), dtype=bool)
    ki, oi = np.nonzero(labels >= 0)
    seen[ki, labels[ki, oi]] = True
    # A found ball whose outward side (from the head centre) faces away is suspect even where the
    # shell would not hide it: seen past profile or from under the brim, the brim cuts it and its
    # centre lifts poorly; better dropped (this keeps the yaw-sweep error at 0.22°, not 0.39°).
    cos_head = outward_cos(R, t, model.points, centre=np.zeros(3))
    hidden_seen = ((cos_head < weights.hidden_cos) & seen).sum(1)
    body = np.zeros(K)
    if torso is not None and torso.width >= weights.body_broad:
        heading = R[:, :, 0] - np.outer(R[:, :, 0] @ up, up)  # head +x, level
        heading /= np.maximum(np.linalg.norm(heading, axis=1, keepdims=True), 1e-9)
        # |sin| of the heading against the shoulder line = |cos| of the neck turn
        along = np.abs(heading @ torso.across)
        body = (np.sqrt(np.maximum(1.0 - along**2, 0.0)) < np.cos(np.radians(weights.max_neck_deg))).astype(np.float64)

    n_used = (labels >= 0).sum(1)
    cost = 0.5 * n_used * (h.rms / weights.sigma_fit) ** 2
    cost = cost + weights.hidden_seen * hidden_seen + weights.dropped * h.drop + weights.body_turned * body
    if prior_R is not None:
        c = (np.einsum("kij,ij->k", R, np.asarray(prior_R)) - 1.0) / 2.0
        ang = np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))
        cost = cost + 0.5 * (ang / weights.prior_sigma_deg) ** 2
    cost = np.where(upright, cost, np.inf)
    return cost, {"hidden_seen": hidden_seen, "dropped": h.drop, "body": body, "seen": seen}


def _missing_balls(model: HelmetModel, h: _Fits, seen: NDArray, near: NDArray, weights: FitWeights,
                   searched: Optional[SearchedArea], shell_centre: NDArray, shell_radius: float) -> tuple[NDArray, NDArray]:
    """(K,) yellow and (K,) blue balls each `near` hypothesis puts plainly in view (outside the shell, facing the
    camera) where this frame's search found none."""
    R, t = h.R, h.t
    K, M = len(R), len(model.points)
    # Visibility of every model ball under each hypothesis: does the helmet hide it from the
    # camera, and does its outward side face away?
    clear, _ = ray_clearance(R, t, model.points, shell_centre=shell_centre, shell_radius=shell_radius)
    cos_shell = outward_cos(R, t, model.points, centre=shell_centre)
    unseen = (clear > weights.visible_clearance) & (cos_shell > weights.visible_cos) & ~seen & near[:, None]
    centres = np.einsum("kij,mj->kmi", R, model.points) + t[:, None]  # (K, M, 3)
    missing = np.zeros((K, M), dtype=bool)
    is_yellow = np.array([c == "yellow" for c in model.colors])
    if searched is None:
        missing = unseen & is_yellow[None]
    else:
        for m in range(M):
            rows_m = np.nonzero(unseen[:, m])[0]
            if len(rows_m):
                missing[rows_m, m] = searched.missing(model.colors[m], centres[rows_m, m])
    return missing[:, is_yellow].sum(1), missing[:, ~is_yellow].sum(1)


def _ranked_result(h: _Fits, cost: NDArray, terms: dict[str, NDArray], n_ranked: int) -> FitResult:
    """The best hypotheses by cost, and the margin to the best one with a clearly different rotation."""
    K = len(h.R)
    order = np.argsort(cost)
    b = int(order[0])
    if not np.isfinite(cost[b]):
        return FitResult(None, 0.0, reason="no upright pose fits the balls", candidates=K)
    margin = np.inf
    for j in order[1:]:
        if not np.isfinite(cost[j]):
            break
        if rotation_angle(h.R[j], h.R[b]) > np.radians(30.0):
            margin = float(cost[j] - cost[b])
            break

    def hyp(j: int) -> Hypothesis:
        return Hypothesis(R=h.R[j], t=h.t[j], labels=h.labels[j], rms=float(h.rms[j]), cost=float(cost[j]),
                          terms={k: float(v[j]) for k, v in terms.items()})

    ranked = [hyp(int(j)) for j in order[:n_ranked] if np.isfinite(cost[j])]
    return FitResult(ranked[0], margin, candidates=K, ranked=ranked)
