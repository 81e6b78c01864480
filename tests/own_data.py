"""Corpora on skeletons that are not GENEA's, at any frame rate: a researcher's own capture.

The synthetic corpus (speech-driven motion on the GENEA skeleton) is written at the rate asked
for, then every BVH is moved onto another skeleton by joint name: each mapped joint takes its
source joint's local rotation (converted to its own channel order), the root its translation.

- ``zeggs``: 75 joints named as the ZEGGS dataset's (``Hips``, ``Spine``..``Spine3``, ``Neck``,
  ``Neck1``, ``Head``, ``HeadEnd``, four-joint fingers and ``*End`` joints), root ``Hips`` with
  six channels ``X/Y/Zposition Zrotation Yrotation Xrotation``, the others ``Zrotation
  Yrotation Xrotation``.
- ``small``: 19 joints (hips, two spine joints, neck, head, arms to the hands, legs to the
  feet), channels ``Xrotation Yrotation Zrotation``.

``python -m tests.own_data OUT --skeleton zeggs --fps 60`` writes one from the shell (a plain
folder of ``name.wav`` + ``name.bvh`` per split, no transcripts unless ``--transcripts``).
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import numpy as np

from cospeech.data.synthetic import write_synthetic_corpus
from cospeech.motion import Motion, Skeleton, genea_skeleton, read_bvh, rotations, write_bvh

# (name, parent, GENEA joint it moves like or None, offset or None for the GENEA joint's)
Joint = tuple[str, str | None, str | None, tuple[float, float, float] | None]


def _zeggs_joints() -> list[Joint]:
    joints: list[Joint] = [
        ("Hips", None, "b_root", (0.0, 95.0, 0.0)),
        ("Spine", "Hips", "b_spine0", None),
        ("Spine1", "Spine", "b_spine1", None),
        ("Spine2", "Spine1", "b_spine2", None),
        ("Spine3", "Spine2", "b_spine3", None),
        ("Neck", "Spine3", "b_neck0", None),
        ("Neck1", "Neck", None, (0.0, 5.0, 0.0)),
        ("Head", "Neck1", "b_head", (0.0, 5.0, 0.0)),
        ("HeadEnd", "Head", None, (0.0, 18.0, 0.0)),
    ]
    for side, s, sign in (("Right", "r", -1.0), ("Left", "l", 1.0)):
        joints += [
            (f"{side}Shoulder", "Spine3", f"b_{s}_shoulder", None),
            (f"{side}Arm", f"{side}Shoulder", f"b_{s}_arm", None),
            (f"{side}ForeArm", f"{side}Arm", f"b_{s}_forearm", (sign * 28.0, 0.0, 0.0)),
            (f"{side}Hand", f"{side}ForeArm", f"b_{s}_wrist", (sign * 24.0, 0.0, 0.0)),
        ]
        for finger, genea in (
            ("Thumb", "thumb"),
            ("Index", "index"),
            ("Middle", "middle"),
            ("Ring", "ring"),
            ("Pinky", "pinky"),
        ):
            parent = f"{side}Hand"
            for k in range(1, 5):
                name = f"{side}Hand{finger}{k}"
                source = f"b_{s}_{genea}{k - 1}" if k < 4 else None
                joints.append((name, parent, source, None if k < 4 else (sign * 1.5, 0.0, 0.0)))
                parent = name
        joints += [
            (f"{side}ForeArmEnd", f"{side}ForeArm", None, (sign * 24.0, 0.0, 0.0)),
            (f"{side}ArmEnd", f"{side}Arm", None, (sign * 28.0, 0.0, 0.0)),
        ]
    for side, s in (("Right", "r"), ("Left", "l")):
        joints += [
            (f"{side}UpLeg", "Hips", f"b_{s}_upleg", None),
            (f"{side}Leg", f"{side}UpLeg", f"b_{s}_leg", None),
            (f"{side}Foot", f"{side}Leg", f"b_{s}_foot", (0.0, -43.0, 0.0)),
            (f"{side}ToeBase", f"{side}Foot", f"b_{s}_toe", None),
            (f"{side}ToeBaseEnd", f"{side}ToeBase", None, (0.0, 0.0, 6.0)),
            (f"{side}LegEnd", f"{side}Leg", None, (0.0, -43.0, 0.0)),
            (f"{side}UpLegEnd", f"{side}UpLeg", None, (0.0, -43.0, 0.0)),
        ]
    return joints


def _small_joints() -> list[Joint]:
    joints: list[Joint] = [
        ("hips", None, "b_root", (0.0, 95.0, 0.0)),
        ("spine", "hips", "b_spine1", (0.0, 15.0, 0.0)),
        ("chest", "spine", "b_spine2", (0.0, 20.0, 0.0)),
        ("neck", "chest", "b_neck0", (0.0, 12.0, 0.0)),
        ("head", "neck", "b_head", None),
    ]
    for side, s, sign in (("left", "l", 1.0), ("right", "r", -1.0)):
        joints += [
            (f"{side}_shoulder", "chest", f"b_{s}_shoulder", None),
            (f"{side}_elbow", f"{side}_shoulder", f"b_{s}_arm", (sign * 15.0, 0.0, 0.0)),
            (f"{side}_wrist", f"{side}_elbow", f"b_{s}_forearm", (sign * 28.0, 0.0, 0.0)),
            (f"{side}_hand", f"{side}_wrist", f"b_{s}_wrist", (sign * 24.0, 0.0, 0.0)),
        ]
    for side, s in (("left", "l"), ("right", "r")):
        joints += [
            (f"{side}_hip", "hips", f"b_{s}_upleg", None),
            (f"{side}_knee", f"{side}_hip", f"b_{s}_leg", None),
            (f"{side}_ankle", f"{side}_knee", f"b_{s}_foot", (0.0, -43.0, 0.0)),
        ]
    return joints


SKELETONS = {
    "zeggs": (_zeggs_joints, ("Zrotation", "Yrotation", "Xrotation")),
    "small": (_small_joints, ("Xrotation", "Yrotation", "Zrotation")),
}


def build(kind: str) -> tuple[Skeleton, dict[str, str]]:
    """The skeleton ``kind`` and its map ``{joint: GENEA joint it moves like}``."""
    joints_of, rotation = SKELETONS[kind]
    genea = genea_skeleton()
    joints = joints_of()
    names = [j[0] for j in joints]
    parents = [-1 if p is None else names.index(p) for _, p, _, _ in joints]
    offsets = [
        off if off is not None else tuple(genea.offsets[genea.index(src)])  # type: ignore[arg-type]
        for _, _, src, off in joints
    ]
    channels = [
        (("Xposition", "Yposition", "Zposition", *rotation) if p is None else rotation)
        for _, p, _, _ in joints
    ]
    ends = [(k, (0.0, 2.0, 0.0)) for k in range(len(names)) if k not in parents]
    skeleton = Skeleton(
        tuple(names), np.array(parents), np.array(offsets), tuple(channels), tuple(ends)
    )
    return skeleton, {name: src for name, _, src, _ in joints if src is not None}


def move(motion: Motion, skeleton: Skeleton, mapping: dict[str, str]) -> Motion:
    """``motion`` (GENEA skeleton) on ``skeleton``: local rotations by name, root translation."""
    source = motion.skeleton
    out = np.broadcast_to(skeleton.rest_channels(), (motion.n_frames, skeleton.n_channels)).copy()
    for name, src in mapping.items():
        j, s = skeleton.index(name), source.index(src)
        matrix = rotations.euler_to_matrix(
            motion.channels[:, source.rotation_columns(s)], source.rotation_order(s)
        )
        out[:, skeleton.rotation_columns(j)] = rotations.matrix_to_euler(
            matrix, skeleton.rotation_order(j)
        )
    root = skeleton.position_columns(0)
    world = source.position_columns(source.index("body_world"))
    assert root is not None and world is not None
    out[:, root] = motion.channels[:, world] + skeleton.offsets[0]
    return Motion(skeleton, out, motion.frame_time)


def write_own_corpus(
    root: str | Path,
    kind: str = "zeggs",
    fps: float = 60.0,
    clips: dict[str, int] | None = None,
    seconds: float = 8.0,
    transcripts: bool = False,
    seed: int = 0,
) -> Path:
    """A plain-folder corpus (``<split>/takeNN.{wav,bvh}``) on skeleton ``kind`` at ``fps``.

    Takes are numbered across the splits in the order trn, val, tst (``take01`` is the first
    training clip), as a capture session's would be.
    """
    root = Path(root)
    skeleton, mapping = build(kind)
    take = 0
    with tempfile.TemporaryDirectory() as tmp:
        genea = write_synthetic_corpus(tmp, clips, seconds, seed=seed, fps=fps)
        for split in ("trn", "val", "tst"):
            split_dir = genea / split
            if not split_dir.is_dir():
                continue
            out = root / split
            out.mkdir(parents=True, exist_ok=True)
            for wav in sorted((split_dir / "wav").glob("*.wav")):
                take += 1
                name = f"take{take:02d}"
                shutil.copy(wav, out / f"{name}.wav")
                bvh = split_dir / "bvh" / f"{wav.stem}.bvh"
                if bvh.is_file():
                    write_bvh(move(read_bvh(bvh), skeleton, mapping), out / f"{name}.bvh")
                tsv = split_dir / "tsv" / f"{wav.stem}.tsv"
                if transcripts and tsv.is_file():
                    shutil.copy(tsv, out / f"{name}.tsv")
    return root


def main(argv: list[str] | None = None) -> None:
    """Writes a corpus from the shell."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out")
    parser.add_argument("--skeleton", choices=sorted(SKELETONS), default="zeggs")
    parser.add_argument("--fps", type=float, default=60.0)
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--train", type=int, default=6)
    parser.add_argument("--val", type=int, default=2)
    parser.add_argument("--test", type=int, default=1)
    parser.add_argument("--transcripts", action="store_true")
    args = parser.parse_args(argv)
    clips = {"trn": args.train, "val": args.val, "tst": args.test}
    clips = {k: v for k, v in clips.items() if v}
    root = write_own_corpus(
        args.out, args.skeleton, args.fps, clips, args.seconds, args.transcripts
    )
    skeleton, _ = build(args.skeleton)
    print(
        f"wrote {sum(clips.values())} clips on a {skeleton.n_joints}-joint skeleton at "
        f"{args.fps:g} fps to {root}"
    )


if __name__ == "__main__":
    main()
