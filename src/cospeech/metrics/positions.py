"""Global joint positions of BVH motion, the input every metric works on.

Metrics compare *positions* (forward kinematics of the rotations), in the file's units
(centimetres for GENEA), never rotation channels: two files with different skeleton exports or
representations are then comparable, and the numbers match the field's scripts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import InputFileError
from cospeech.motion import GENEA2022_FULL_BODY, GENEA2022_UPPER_BODY, Motion, read_bvh
from cospeech.motion.kinematics import joint_positions

__all__ = [
    "JOINT_SETS",
    "PositionSequence",
    "joint_subset",
    "load_folder",
    "load_positions",
    "motion_positions",
]

#: Named joint sets: the GENEA 2022 preset's full body (25 joints) and upper body (19 joints).
JOINT_SETS: dict[str, tuple[str, ...]] = {
    "full": GENEA2022_FULL_BODY,
    "upper": GENEA2022_UPPER_BODY,
}


@dataclass(frozen=True)
class PositionSequence:
    """One clip's global joint positions.

    Args:
        name: The clip (a file stem).
        positions: ``(F, J, 3)`` float64, in the file's units.
        fps: Frame rate.
        joints: The joint names, in the order of ``positions``' second axis.
    """

    name: str
    positions: NDArray[np.float64]
    fps: float
    joints: tuple[str, ...]

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.positions.shape[0])


def joint_subset(motion: Motion, joints: str | Sequence[str] | None, source: object) -> list[int]:
    """Indices of ``joints`` in ``motion``'s skeleton (all joints for ``None`` or ``"all"``).

    Raises:
        InputFileError: Naming ``source`` when a joint is missing or the set name unknown.
    """
    names = motion.skeleton.names
    if joints is None or joints == "all":
        return list(range(len(names)))
    if isinstance(joints, str):
        if joints not in JOINT_SETS:
            choices = ", ".join(["all", *JOINT_SETS])
            raise InputFileError(f"unknown joint set {joints!r}; expected one of {choices}")
        joints = JOINT_SETS[joints]
    index = {n: i for i, n in enumerate(names)}
    missing = [j for j in joints if j not in index]
    if missing:
        raise InputFileError(
            f"skeleton has no joint(s) {', '.join(missing[:5])}"
            f"{' ...' if len(missing) > 5 else ''}; expected every joint of the chosen set",
            str(source),
        )
    return [index[j] for j in joints]


def motion_positions(
    motion: Motion, joints: str | Sequence[str] | None = None, name: str = "motion"
) -> PositionSequence:
    """Global positions of ``joints`` (a set name, a list of names, or all) of ``motion``."""
    cols = joint_subset(motion, joints, name)
    positions = joint_positions(motion)[:, cols]
    names = tuple(motion.skeleton.names[c] for c in cols)
    return PositionSequence(name, np.ascontiguousarray(positions), motion.fps, names)


def load_positions(
    path: str | PathLike[str], joints: str | Sequence[str] | None = None
) -> PositionSequence:
    """Reads a BVH file and returns its global joint positions.

    Raises:
        BVHError: The file is malformed.
        InputFileError: A requested joint is missing.
    """
    path = Path(path)
    return replace(motion_positions(read_bvh(path), joints, str(path)), name=path.stem)


def load_folder(
    folder: str | PathLike[str],
    joints: str | Sequence[str] | None = None,
    progress: bool = False,
    desc: str = "read",
) -> list[PositionSequence]:
    """Every ``*.bvh`` of a folder, sorted by name, as positions.

    Raises:
        InputFileError: The folder is missing or has no BVH files, or frame rates differ.
    """
    from tqdm import tqdm

    folder = Path(folder)
    if not folder.is_dir():
        raise InputFileError("folder not found", folder)
    files = sorted(folder.glob("*.bvh"))
    if not files:
        raise InputFileError("no .bvh files in this folder", folder)
    out = [load_positions(f, joints) for f in tqdm(files, desc=desc, disable=not progress)]
    rates = {round(s.fps, 6) for s in out}
    if len(rates) > 1:
        raise InputFileError(
            f"frame rates differ between files ({', '.join(f'{r:g}' for r in sorted(rates))} "
            "fps); expected one rate",
            folder,
        )
    return out
