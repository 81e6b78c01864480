"""Turn a BVH file into the preset's 78-d (or 57-d) motion features and back.

    python examples/bvh_to_features.py [clip.bvh] [--upper] [-o out.bvh]

Without a file it animates the synthetic GENEA-like skeleton. Prints the feature shape and the
largest change of any modelled channel through encode -> decode, and writes the decoded motion.
"""

from __future__ import annotations

import argparse

import numpy as np

from cospeech.motion import (
    GENEA2022_FULL_BODY,
    GENEA2022_ROOT,
    GENEA2022_UPPER_BODY,
    ExpMapRepresentation,
    genea_skeleton,
    read_bvh,
    savgol_smooth,
    smooth_random_motion,
    write_bvh,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bvh", nargs="?", help="a GENEA 2022 BVH file (default: synthetic)")
    parser.add_argument("--upper", action="store_true", help="upper body (57-d) instead of 78-d")
    parser.add_argument("-o", "--out", default="decoded.bvh")
    args = parser.parse_args()

    motion = read_bvh(args.bvh) if args.bvh else smooth_random_motion(genea_skeleton(), 300)
    joints, root = (
        (GENEA2022_UPPER_BODY, None) if args.upper else (GENEA2022_FULL_BODY, GENEA2022_ROOT)
    )
    rep = ExpMapRepresentation(joints=joints, root=root, fill="mean").fit(motion)
    features = rep.encode(motion).astype(np.float32)
    print(f"{motion.n_frames} frames at {motion.fps:g} fps -> features {features.shape}")
    decoded = rep.decode(savgol_smooth(features), motion.frame_time)
    cols = [
        c for j in rep.skeleton.indices(rep.joint_names) for c in rep.skeleton.rotation_columns(j)
    ]
    change = np.abs(decoded.channels[:, cols] - motion.channels[:, cols]).max()
    print(f"largest change of a modelled rotation channel after smoothing: {change:.3f} degrees")
    write_bvh(decoded, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
