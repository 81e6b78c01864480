"""``Character``: the skeleton motion is put on, read from a BVH file."""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import BVHError, MotionError
from cospeech.motion.bvh import read_bvh
from cospeech.motion.skeleton import Skeleton

__all__ = ["Character"]

# Files people have their characters in, which are not BVH.
_OTHER_FORMATS = {".fbx", ".glb", ".gltf", ".dae", ".blend", ".obj", ".usd", ".usdz", ".vrm"}


@dataclass(frozen=True, eq=False)
class Character:
    """A character's skeleton: its hierarchy, rest pose and frame rate.

    Args:
        skeleton: The hierarchy (names, offsets, channel orders).
        fps: The frame rate its motion is written at.
        name: For reports and messages (the file's name).
        rest: ``(C,)`` channel values of its rest pose, or None for the zero pose (every
            rotation zero, the offsets), a BVH file's own rest pose.
    """

    skeleton: Skeleton
    fps: float = 30.0
    name: str = "character"
    rest: NDArray[np.float64] | None = None

    @classmethod
    def read(cls, path: str | PathLike[str], rest_frame: int | None = None) -> Character:
        """The character of a BVH file, whose motion is not used.

        Args:
            path: The BVH file.
            rest_frame: A frame of the file to be the rest pose instead of the zero pose, for
                skeletons whose zero pose is not a body's pose (every bone along +X, as in
                LAFAN1's files).

        Raises:
            BVHError: The file is not a readable BVH, naming its line.
            MotionError: ``rest_frame`` is not one of its frames.
        """
        try:
            motion = read_bvh(path)
        except BVHError as exc:
            suffix = Path(path).suffix.lower()
            if suffix == ".bvh":
                raise
            hint = "export its skeleton as BVH first (Blender: File > Export > Motion Capture)"
            raise BVHError(
                f"{exc.message}; a character is read from a BVH file"
                + (f": {hint}" if suffix in _OTHER_FORMATS else ""),
                exc.path,
                exc.line,
            ) from None
        rest = None
        if rest_frame is not None:
            if not 0 <= rest_frame < motion.n_frames:
                frames = (
                    "1 frame (0)"
                    if motion.n_frames == 1
                    else (f"{motion.n_frames} frames (0 to {motion.n_frames - 1})")
                )
                raise MotionError(f"{path}: rest frame {rest_frame}: the file has {frames}")
            rest = motion.channels[rest_frame].copy()
        return cls(motion.skeleton, motion.fps, Path(path).name, rest)

    def zero_pose_is_a_line(self) -> bool:
        """Whether the zero pose is not a body's: the feet on the same side of the hips as the head.

        LAFAN1's and Bandai Namco's files lay every bone along +X in it, each frame standing the
        body up. False where the roles to tell are missing.
        """
        from cospeech.motion.retarget.mapping import rest_positions
        from cospeech.motion.retarget.roles import find_roles

        roles = find_roles(self.skeleton).roles
        top = roles.get("head", roles.get("neck"))
        feet = [
            roles[r] for r in ("left_foot", "right_foot", "left_leg", "right_leg") if r in roles
        ]
        if "hips" not in roles or top is None or not feet:
            return False
        rest = rest_positions(self.skeleton)
        up = rest[top] - rest[roles["hips"]]
        down = rest[feet[0]] - rest[roles["hips"]]
        norms = float(np.linalg.norm(up) * np.linalg.norm(down))
        return norms > 0 and float(up @ down) / norms > 0.0

    def rest_channels(self) -> NDArray[np.float64]:
        """``(C,)`` channel values of the rest pose."""
        return self.skeleton.rest_channels() if self.rest is None else self.rest.copy()
