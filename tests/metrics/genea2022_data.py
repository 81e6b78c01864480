"""BVH files with the GENEA 2022 export's hierarchy, for the ``genea2022`` protocol's tests.

The hierarchy is the 83 joints of the GENEA 2022 (Talking With Hands) export in their file
order, face and scapula joints included: the official scripts' 58 joints are a subset of it.
The offsets are plausible proportions, not the capture subject's; position channels sit at the
offsets plus a small constant, as in the real export (where every joint has 6 channels).

Used by the tests and by ``make_genea2022_reference.py``, which ran GENEA's own scripts on the
same files: the files must stay byte-identical (the reference records their sha256).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from cospeech.motion import Motion, Skeleton
from cospeech.motion.genea import GENEA_CHANNELS
from cospeech.motion.synthetic import smooth_random_motion

#: (name, parent name, offset) in the export's depth-first file order.
_FINGERS_R = [("index", 1), ("ring", 1), ("middle", 1), ("pinky", 1), ("thumb", 0)]
_FINGERS_L = [("thumb", 0), ("index", 1), ("middle", 1), ("ring", 1), ("pinky", 1)]
_SPREAD = {"thumb": 2.0, "index": 1.0, "middle": 0.0, "ring": -1.0, "pinky": -2.0}


def _hierarchy() -> list[tuple[str, str | None, tuple[float, float, float]]]:
    out: list[tuple[str, str | None, tuple[float, float, float]]] = [
        ("body_world", None, (0.0, 0.0, 0.0)),
        ("b_root", "body_world", (0.0, 92.0, 0.5)),
        ("b_spine0", "b_root", (0.2, 4.0, -1.0)),
        ("b_spine1", "b_spine0", (0.1, 11.0, 1.5)),
        ("b_spine2", "b_spine1", (0.1, 10.5, -2.0)),
        ("b_spine3", "b_spine2", (0.1, 18.0, -1.5)),
        ("b_neck0", "b_spine3", (0.2, 12.5, 3.0)),
        ("b_head", "b_neck0", (0.1, 6.5, 3.0)),
        ("b_head_null", "b_head", (0.0, 18.0, 0.5)),
        ("b_l_eye", "b_head", (3.2, 7.0, 8.5)),
        ("b_r_eye", "b_head", (-3.2, 7.0, 8.5)),
        ("b_jaw", "b_head", (0.0, 1.0, 2.0)),
        ("b_jaw_null", "b_jaw", (0.0, -5.0, 9.0)),
        ("b_teeth", "b_jaw", (0.0, -1.5, 7.0)),
        ("b_tongue0", "b_jaw", (0.0, -0.5, 3.0)),
        ("b_tongue1", "b_tongue0", (0.0, 0.3, 1.2)),
        ("b_tongue2", "b_tongue1", (0.0, 0.2, 1.1)),
        ("b_tongue3", "b_tongue2", (0.0, 0.1, 1.0)),
        ("b_tongue4", "b_tongue3", (0.0, 0.0, 0.9)),
        ("b_l_tongue4_1", "b_tongue4", (0.6, 0.0, 0.2)),
        ("b_r_tongue4_1", "b_tongue4", (-0.6, 0.0, 0.2)),
        ("b_l_tongue3_1", "b_tongue3", (0.8, 0.0, 0.2)),
        ("b_r_tongue3_1", "b_tongue3", (-0.8, 0.0, 0.2)),
        ("b_l_tongue2_1", "b_tongue2", (0.9, 0.0, 0.2)),
        ("b_r_tongue2_1", "b_tongue2", (-0.9, 0.0, 0.2)),
        ("b_r_tongue1_1", "b_tongue1", (-1.0, 0.0, 0.2)),
        ("b_l_tongue1_1", "b_tongue1", (1.0, 0.0, 0.2)),
    ]

    def arm(side: str, sign: float, fingers: list[tuple[str, int]], delt: bool) -> None:
        out.append((f"b_{side}_shoulder", "b_spine3", (sign * 2.5, 7.0, 2.0)))
        if delt:
            out.append((f"p_{side}_delt", f"b_{side}_shoulder", (sign * 14.0, -2.0, -1.0)))
        out.append((f"p_{side}_scap", f"b_{side}_shoulder", (sign * 15.5, -1.0, -4.5)))
        chain = [("arm", (sign * 1.0, -4.0, 0.5)), ("arm_twist", (sign * 4.5, -11.0, 1.0))]
        chain += [("forearm", (sign * 5.0, -14.0, 2.0)), ("wrist_twist", (sign * 4.0, -12.0, 5.0))]
        chain += [("wrist", (sign * 1.0, -1.5, 1.5))]
        parent = f"p_{side}_scap"
        for name, off in chain:
            out.append((f"b_{side}_{name}", parent, off))
            parent = f"b_{side}_{name}"
        for finger, first in fingers:
            s = _SPREAD[finger]
            parent = f"b_{side}_wrist"
            for k in range(first, 4):
                off = (
                    sign * (3.0 if k == first else 2.2 - 0.3 * k),
                    -2.5,
                    s * (1.0 if k == first else 0.2),
                )
                out.append((f"b_{side}_{finger}{k}", parent, off))
                parent = f"b_{side}_{finger}{k}"

    arm("r", -1.0, _FINGERS_R, delt=False)
    arm("l", 1.0, _FINGERS_L, delt=True)
    out.append(("p_navel", "b_spine2", (0.0, -6.0, 11.0)))
    for side, sign in (("r", -1.0), ("l", 1.0)):
        parent = "b_root"
        for name, off in (
            ("upleg", (sign * 9.0, -4.0, 0.5)),
            ("leg", (sign * 1.5, -37.0, 3.0)),
            ("foot_twist", (0.0, -20.0, -1.5)),
            ("foot", (0.3, -21.0, -2.0)),
        ):
            out.append((f"b_{side}_{name}", parent, off))
            parent = f"b_{side}_{name}"
    return out


def genea2022_export_skeleton() -> Skeleton:
    """The 83-joint GENEA 2022 export hierarchy, 6 channels on every joint."""
    rows = _hierarchy()
    index = {name: i for i, (name, _, _) in enumerate(rows)}
    parents = [-1 if p is None else index[p] for _, p, _ in rows]
    leaves = [i for i in range(len(rows)) if i not in set(parents)]
    return Skeleton(
        names=tuple(n for n, _, _ in rows),
        parents=np.asarray(parents),
        offsets=np.asarray([o for _, _, o in rows]),
        channels=tuple(GENEA_CHANNELS for _ in rows),
        end_sites=tuple((j, (0.0, 1.0, 0.0)) for j in leaves),
    )


#: Clip stems and lengths (frames at 30 fps): longer than the 174 coordinates, so CCA is not 1.
CLIPS: dict[str, int] = {"clip_a": 420, "clip_b": 450, "clip_c": 480}

#: The conditions compared with ``natural``: how each is made from the natural clip.
CONDITIONS = ("smoothed", "noisy", "shifted", "sixty_fps", "other")


def _natural(skeleton: Skeleton, stem: str, frames: int, fps: float, seed: int = 0) -> Motion:
    seed += sum(map(ord, stem))
    m = smooth_random_motion(skeleton, frames, fps, seed, amplitude=6.0, root_travel=4.0)
    jitter = np.random.default_rng(seed).uniform(-0.05, 0.05, skeleton.n_channels)
    for j in range(1, skeleton.n_joints):  # non-root position channels: offset + a constant
        cols = skeleton.position_columns(j)
        if cols is not None:
            m.channels[:, cols] += jitter[cols]
    return m


def _condition(natural: Motion, condition: str, rng: np.random.Generator) -> Motion:
    sk = natural.skeleton
    rot = [c for j in range(sk.n_joints) for c in sk.rotation_columns(j)]
    ch = natural.channels.copy()
    if condition == "smoothed":
        padded = np.pad(ch[:, rot], ((3, 3), (0, 0)), mode="edge")
        ch[:, rot] = np.mean([padded[i : i + len(ch)] for i in range(7)], axis=0)
    elif condition == "noisy":
        ch[:, rot] += rng.normal(0.0, 0.4, (len(ch), len(rot)))
    elif condition == "shifted":
        ch = np.roll(ch, 20, axis=0)
    else:
        raise ValueError(condition)
    return Motion(sk, ch, natural.frame_time)


def write_genea2022_files(root: Path) -> dict[str, str]:
    """Writes ``root/<set>/<clip>.bvh`` for ``natural`` and every condition.

    ``sixty_fps`` is another motion of the same kind at 60 fps (the protocol downsamples it);
    ``other`` an unrelated one, 30 frames shorter (CCA cuts pairs to the shorter clip).

    Returns:
        ``{"<set>/<clip>.bvh": sha256}`` of every file written.
    """
    sk = genea2022_export_skeleton()
    rng = np.random.default_rng(2022)
    hashes: dict[str, str] = {}
    for stem, frames in CLIPS.items():
        natural = _natural(sk, stem, frames, 30.0)
        motions = {"natural": natural}
        for condition in CONDITIONS:
            if condition == "sixty_fps":
                motions[condition] = _natural(sk, stem, 2 * frames + 1, 60.0, seed=7)
            elif condition == "other":  # unrelated motion of the same kind
                motions[condition] = _natural(sk, stem, frames - 30, 30.0, seed=13)
            else:
                motions[condition] = _condition(natural, condition, rng)
        for name, motion in motions.items():
            path = root / name / f"{stem}.bvh"
            path.parent.mkdir(parents=True, exist_ok=True)
            motion.to_bvh(path)
            hashes[f"{name}/{stem}.bvh"] = hashlib.sha256(path.read_bytes()).hexdigest()
    return hashes
