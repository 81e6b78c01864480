"""Global joint positions of BVH motion, the input every metric works on.

Metrics compare *positions* (forward kinematics of the rotations), in the file's units
(centimetres for GENEA), never rotation channels: two files with different skeleton exports or
representations are then comparable.

Two protocols make them: ``"default"``, the physically correct positions (a joint's position
channels replace its offset, as Blender and MotionBuilder read BVH) at the file's own rate, for
any skeleton; ``"genea2022"``, the coordinates of GENEA 2022's official scripts (see
:mod:`cospeech.metrics.genea2022`), to put numbers next to the GENEA 2022 tables.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import ConfigError, InputFileError
from cospeech.metrics.genea2022 import FPS, genea2022_positions
from cospeech.motion import GENEA2022_FULL_BODY, GENEA2022_UPPER_BODY, Motion, read_bvh
from cospeech.motion.kinematics import joint_positions
from cospeech.motion.resample import check_fps, resample, same_rate

__all__ = [
    "JOINT_SETS",
    "PROTOCOLS",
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


#: Evaluation protocols: how positions are made and metrics computed.
PROTOCOLS: tuple[str, ...] = ("default", "genea2022")


def check_protocol(protocol: str, joints: str | Sequence[str] | None) -> None:
    """Refuses an unknown protocol, or a joint set given with one that fixes its own.

    Raises:
        ConfigError: Naming the field and the choices.
    """
    if protocol not in PROTOCOLS:
        raise ConfigError(f"protocol: unknown {protocol!r}; expected one of {', '.join(PROTOCOLS)}")
    if protocol != "default" and joints is not None:
        raise ConfigError(
            f"joints: the {protocol} protocol fixes its joints (the 58 of GENEA's bvh2npy.py); "
            "leave joints unset"
        )


def joint_difference(joints: Sequence[str], reference: Sequence[str]) -> str:
    """How ``joints`` differ from ``reference``: ``"lacks a, b; has extra c"`` or the order."""
    missing = [j for j in reference if j not in joints]
    extra = [j for j in joints if j not in reference]
    if missing or extra:
        return "; ".join(
            f"{label} {', '.join(js[:5])}{' ...' if len(js) > 5 else ''}"
            for label, js in (("lacks", missing), ("has extra", extra))
            if js
        )
    first = next(i for i, (a, b) in enumerate(zip(joints, reference, strict=True)) if a != b)
    return (
        f"has the same joints in another order (joint {first} is {joints[first]!r}, "
        f"not {reference[first]!r})"
    )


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
    path: str | PathLike[str],
    joints: str | Sequence[str] | None = None,
    protocol: str = "default",
    fps: float | None = None,
) -> PositionSequence:
    """Reads a BVH file and returns its global joint positions.

    Args:
        path: The BVH file.
        joints: A set name, a list of names, or all (``None``); only with ``"default"``.
        protocol: ``"default"`` (physically correct bones) or ``"genea2022"`` (GENEA 2022's
            coordinates: 30 fps, OFFSET + position channels, the 58 joints of ``bvh2npy.py`` in
            file order; save ``positions.reshape(F, -1)`` for a ``.npy`` the official scripts
            read).
        fps: With ``"default"``, the rate to resample the motion to before its positions are
            taken (:func:`cospeech.motion.resample`); the file's own rate when ``None``.

    Raises:
        BVHError: The file is malformed.
        InputFileError: A requested joint is missing, or the file does not suit the protocol.
        ConfigError: Unknown protocol, or joints given with ``"genea2022"``.
    """
    check_protocol(protocol, joints)
    path = Path(path)
    motion = read_bvh(path)
    if protocol == "genea2022":
        positions, names = genea2022_positions(motion, path)
        return PositionSequence(path.stem, positions, float(FPS), names)
    if fps is not None and not same_rate(motion.fps, fps):
        motion = resample(motion, fps)
    return replace(motion_positions(motion, joints, str(path)), name=path.stem)


def load_folder(
    folder: str | PathLike[str],
    joints: str | Sequence[str] | None = None,
    progress: bool = False,
    desc: str = "read",
    protocol: str = "default",
    fps: float | None = None,
) -> list[PositionSequence]:
    """Every ``*.bvh`` of a folder, sorted by name, as positions (see :func:`load_positions`).

    Files at another rate than ``fps`` (by default, than the first file's) are resampled to it,
    with a warning that says how many; the ``"genea2022"`` protocol brings each to 30 fps itself.

    Raises:
        InputFileError: The folder is missing or has no BVH files, or the joints differ.
    """
    check_protocol(protocol, joints)
    from tqdm import tqdm

    folder = Path(folder)
    if not folder.is_dir():
        raise InputFileError("folder not found", folder)
    files = sorted(folder.glob("*.bvh"))
    if not files:
        raise InputFileError("no .bvh files in this folder", folder)
    out = [
        load_positions(f, joints, protocol) for f in tqdm(files, desc=desc, disable=not progress)
    ]
    target = out[0].fps if fps is None else check_fps(fps, "fps")
    others = [f for s, f in zip(out, files, strict=True) if not same_rate(s.fps, target)]
    if others and protocol == "default":
        rates = sorted({round(s.fps, 6) for s in out if not same_rate(s.fps, target)})
        listed = ", ".join(f"{r:g}" for r in rates)
        warnings.warn(
            f"{folder}: {len(others)} of {len(files)} file(s) at {listed} fps (the first: "
            f"{others[0].name}) resampled to {target:g} fps",
            stacklevel=2,
        )
        out = [
            load_positions(f, joints, protocol, target) if f in others else s
            for s, f in zip(out, files, strict=True)
        ]
    for s, f in zip(out, files, strict=True):
        if s.joints != out[0].joints:
            what = joint_difference(s.joints, out[0].joints)
            hint = " (or choose a shared joint set with --joints)" if protocol == "default" else ""
            raise InputFileError(
                f"{what}, against {files[0].name}; expected the same joints in every file{hint}",
                f,
            )
    return out
