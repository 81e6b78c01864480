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
            if Path(path).suffix.lower() not in _OTHER_FORMATS:
                raise
            raise BVHError(
                f"{exc.message}; a character is read from BVH: export its skeleton as BVH "
                "first (Blender: File > Export > Motion Capture (.bvh))",
                exc.path,
                exc.line,
            ) from None
        rest = None
        if rest_frame is not None:
            if not 0 <= rest_frame < motion.n_frames:
                raise MotionError(
                    f"{path}: rest frame {rest_frame}: the file has {motion.n_frames} frames "
                    f"(0 to {motion.n_frames - 1})"
                )
            rest = motion.channels[rest_frame].copy()
        return cls(motion.skeleton, motion.fps, Path(path).name, rest)

    def rest_channels(self) -> NDArray[np.float64]:
        """``(C,)`` channel values of the rest pose."""
        return self.skeleton.rest_channels() if self.rest is None else self.rest.copy()
