"""The GENEA Challenge 2022 numerical evaluation, as its official scripts compute it.

github.com/genea-workshop/genea_numerical_evaluations computed the challenge's (and the
preset paper's Table 3) average jerk and acceleration, speed and acceleration histograms and
their Hellinger distances, and CCA. Every step here mirrors one of its lines, quirks included,
so the numbers can stand next to the published ones:

- ``bvh2npy.py``: pymo's ``DownSampler(tgt_fps=30)`` keeps ``values[0:-1:rate]`` (the last
  frame is dropped, even at 30 fps); pymo's forward kinematics takes a non-root joint's bone as
  its OFFSET **plus** its position channels (GENEA 2022 files have position channels about equal
  to the offsets on every joint, so the bones come out about twice as long) and the root's
  position as its position channels alone; the 58 ``target_joints``, in the file's joint order.
- ``calk_jerk_or_acceleration.py``: per clip, the mean over frames of each joint's derivative
  norm times ``30**n``, averaged over joints; over clips, the mean and population std.
- ``calc_histogram.py``: each clip's ``(frames, 174)`` coordinates lose their first 8 columns
  (``[:, 8:]``, "remove hips which are fixed"), so the remaining 166 are read as 55 triplets that
  straddle joints (the 166th column is unused); norms of the first or second difference times 30
  or 900; one ``np.histogram`` per triplet over ``np.arange(0, 49 + w, w)`` (values outside are
  dropped), summed into one ``Total`` histogram per set.
- ``hellinger_distance.py``: ``sqrt(1 - sum(sqrt(p q)))`` of the two normalised totals.
- ``calc_cca.py`` / ``cca.py``: per clip pair cut to the shorter one, scikit-learn's one-component
  CCA of the coordinates that vary (std > 1e-8) on each side, its iteration and stopping rule
  included (see :func:`canonical_correlation`); mean and std over pairs, and once on all frames
  ("global").
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import InputFileError
from cospeech.motion import Motion
from cospeech.motion.kinematics import forward_kinematics, local_rotations

__all__ = [
    "GENEA2022_EVALUATION_JOINTS",
    "HISTOGRAM_WIDTH",
    "canonical_correlation",
    "cca_scores",
    "genea2022_positions",
    "pooled_histogram",
    "script_hellinger",
]

#: The official scripts' frame rate (hard-coded in every script).
FPS = 30

#: ``-w 0.05`` of the scripts' README: the histogram bin width, cm/s (cm/s^2).
HISTOGRAM_WIDTH = 0.05

#: ``target_joints`` of ``bvh2npy.py`` (its "56 joints" list, which has 58).
GENEA2022_EVALUATION_JOINTS: frozenset[str] = frozenset(
    ["p_r_scap", "p_l_scap", "body_world", "b_root", "b_spine0", "b_spine1", "b_spine2"]
    + ["b_spine3", "b_neck0", "b_head"]
    + [f"b_{s}_{j}" for s in "lr" for j in ("upleg", "leg")]
    + [
        f"b_{s}_{j}"
        for s in "lr"
        for j in ("shoulder", "arm", "arm_twist", "forearm", "wrist_twist", "wrist")
    ]
    + [
        f"b_{s}_{f}{k}"
        for s in "lr"
        for f in ("pinky", "ring", "middle", "index")
        for k in (1, 2, 3)
    ]
    + [f"b_{s}_thumb{k}" for s in "lr" for k in range(4)]
)


def _pymo_translations(motion: Motion) -> NDArray[np.float64]:
    """``(F, J, 3)`` local translations as pymo's ``MocapParameterizer('position')`` takes them."""
    sk = motion.skeleton
    out = np.zeros((motion.n_frames, sk.n_joints, 3))
    for j in range(sk.n_joints):
        cols = sk.position_columns(j)
        channels = 0.0 if cols is None else motion.channels[:, cols]
        # Root: its position channels (pymo ignores a root's OFFSET); others: OFFSET + channels.
        out[:, j] = channels if sk.parents[j] < 0 else sk.offsets[j] + channels
    return out


def genea2022_positions(
    motion: Motion, source: object = "motion"
) -> tuple[NDArray[np.float64], tuple[str, ...]]:
    """``bvh2npy.py``'s coordinates of one motion: ``((F', 58, 3), joint names)``.

    Raises:
        InputFileError: Naming ``source``: the rate is not a multiple of 30 fps, the skeleton
            lacks one of the 58 joints, or too few frames are left.
    """
    rate_in = round(motion.fps)
    if rate_in % FPS or rate_in < FPS:
        raise InputFileError(
            f"{motion.fps:g} fps; the genea2022 protocol downsamples to 30 fps by an integer "
            "factor (bvh2npy.py's DownSampler), so it expects 30, 60, 90, ... fps",
            str(source),
        )
    sk = motion.skeleton
    missing = sorted(GENEA2022_EVALUATION_JOINTS.difference(sk.names))
    if missing:
        raise InputFileError(
            f"skeleton has no joint(s) {', '.join(missing[:5])}{' ...' if len(missing) > 5 else ''}"
            "; the genea2022 protocol needs the 58 joints of the GENEA 2022 export that "
            "bvh2npy.py lists (use the default protocol for other skeletons)",
            str(source),
        )
    kept = motion.slice_frames(slice(0, -1, rate_in // FPS))  # values[0:-1:rate]
    if kept.n_frames < 4:
        raise InputFileError(
            f"{motion.n_frames} frame(s) leave {kept.n_frames} at 30 fps (bvh2npy.py drops the "
            "last frame); the jerk needs 4 or more",
            str(source),
        )
    rotations = local_rotations(kept)
    for j in range(sk.n_joints):  # pymo leaves joints with fewer than 3 rotations unrotated
        if 0 < len(sk.rotation_columns(j)) < 3:
            rotations[:, j] = np.eye(3)
    positions, _ = forward_kinematics(sk.parents, rotations, _pymo_translations(kept))
    cols = [j for j, name in enumerate(sk.names) if name in GENEA2022_EVALUATION_JOINTS]
    return np.ascontiguousarray(positions[:, cols]), tuple(sk.names[c] for c in cols)


def _norms(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Euclidean norm of consecutive triplets of columns: ``(N, 3K + r)`` -> ``(N, K)``."""
    k = x.shape[1] // 3
    t = x[:, : 3 * k].reshape(len(x), k, 3)
    return np.asarray(np.sqrt((t * t).sum(-1)), dtype=np.float64)


def pooled_histogram(
    sequences: Sequence[NDArray[np.floating]], order: int, width: float = HISTOGRAM_WIDTH
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """``calc_histogram.py``'s ``Total`` histogram of a set: ``(counts, edges)``.

    Args:
        sequences: Each ``(F, 58, 3)`` protocol coordinates.
        order: 1 velocity (cm/s), 2 acceleration (cm/s^2).
        width: Bin width.
    """
    scale = {1: (FPS,), 2: (FPS, FPS)}[order]
    values = []
    for s in sequences:
        flat = np.asarray(s, np.float64).reshape(len(s), -1)[:, 8:]
        v = _norms(np.diff(flat, n=order, axis=0))
        for factor in scale:  # `norms * 30 * 30`, left to right, as the script multiplies
            v = v * factor
        values.append(v)
    pooled = np.concatenate(values)
    edges = np.arange(0, 49 + width, width)
    total = np.zeros(len(edges) - 1, dtype=np.int64)
    for i in range(pooled.shape[1]):
        total += np.histogram(pooled[:, i], bins=edges)[0]
    return total, edges


def script_hellinger(h1: NDArray[np.number], h2: NDArray[np.number]) -> float:
    """``hellinger_distance.py``'s ``sqrt(1 - sum(sqrt(p q)))`` of two count histograms.

    Where rounding takes ``1 - sum`` below zero (identical histograms) the script's square root
    gives nan; this gives 0. Empty histograms (every value beyond the last edge) give nan.
    """
    p = np.asarray(h1, np.float64)
    q = np.asarray(h2, np.float64)
    if p.sum() == 0 or q.sum() == 0:
        return float("nan")
    return float(np.sqrt(max(1.0 - np.sum(np.sqrt((p / p.sum()) * (q / q.sum()))), 0.0)))


def _pinv(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Pseudo-inverse cutting singular values below ``1e6 * eps`` of the largest (as sklearn)."""
    u, s, vt = np.linalg.svd(x, full_matrices=False)
    rank = int(np.sum(s > s.max() * 1e6 * np.finfo(np.float64).eps))
    inverse: NDArray[np.float64] = ((u[:, :rank] / s[:rank]) @ vt[:rank]).T
    return inverse


def canonical_correlation(
    a: NDArray[np.floating], b: NDArray[np.floating], max_iter: int = 1500, tol: float = 1e-6
) -> float:
    """``cca.py``'s CCA coefficient of ``a: (N, D_a)`` and ``b: (N, D_b)``.

    ``cca.py`` keeps the columns that vary (std > 1e-8) on each side, fits scikit-learn's
    ``CCA(n_components=1, max_iter=1500)`` and returns the Pearson correlation of the two scores.
    That fit is a power iteration (mode B: alternating least squares through pseudo-inverses,
    from the first non-zero column of the standardised ``b``) that stops once the squared change
    of ``a``'s weights is below ``tol``. On motion, whose leading canonical correlations all lie
    near 1, it stops before it reaches the first canonical correlation, and the scripts report
    where it stopped: so the same iteration runs here (scikit-learn is no dependency of cospeech).
    """
    eps = np.finfo(np.float64).eps
    sides = []
    for x in (a, b):
        x = np.asarray(x, np.float64)
        x = x[:, np.std(x, axis=0) > 1e-8]
        if x.shape[1] == 0 or len(x) < 2:
            return float("nan")
        x = x - x.mean(0)
        sd = x.std(0, ddof=1)
        sides.append(x / np.where(sd == 0, 1.0, sd))
    x, y = sides
    y[:, np.all(np.abs(y) < 10 * eps, axis=0)] = 0.0
    y_score = next(col for col in y.T if np.any(np.abs(col) > eps))
    x_inv, y_inv = _pinv(x), _pinv(y)
    previous = None
    for _ in range(max_iter):
        wx = x_inv @ y_score
        wx = wx / (np.sqrt(wx @ wx) + eps)
        x_score = x @ wx
        wy = y_inv @ x_score
        wy = wy / (np.sqrt(wy @ wy) + eps)
        y_score = (y @ wy) / (wy @ wy + eps)
        if y.shape[1] == 1 or (previous is not None and (wx - previous) @ (wx - previous) < tol):
            break
        previous = wx
    u, v = x @ wx, y @ wy
    u, v = u - u.mean(), v - v.mean()
    return float(np.clip((u @ v) / (np.sqrt(u @ u) * np.sqrt(v @ v)), -1.0, 1.0))


def cca_scores(
    pairs: Sequence[tuple[NDArray[np.floating], NDArray[np.floating]]],
) -> tuple[list[float], float]:
    """``calc_cca.py``: per-pair CCA (pairs cut to the shorter) and the global one.

    Args:
        pairs: ``(generated, natural)`` protocol coordinates, each ``(F, 58, 3)``.

    Returns:
        ``(per-pair values without nans, global value over all frames)``.
    """
    cut = []
    for g, n in pairs:
        k = min(len(g), len(n))
        cut.append((np.reshape(g[:k], (k, -1)), np.reshape(n[:k], (k, -1))))
    per_pair = [canonical_correlation(n, g) for g, n in cut]
    joined = canonical_correlation(
        np.concatenate([g for g, _ in cut]), np.concatenate([n for _, n in cut])
    )
    return [v for v in per_pair if not np.isnan(v)], joined
