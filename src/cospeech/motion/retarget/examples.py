"""Stand-in characters of each naming scheme, to try retargeting without a download.

Each is a humanoid of plausible proportions, built the way its family's files are: Mixamo's
``mixamorig:`` names in an A-pose with finger tips; 3ds Max Biped's ``Bip01`` names, Z up,
facing -Y, in inches, with two fingers; a CMU-like ``Hips/LeftArm`` skeleton in metres with its
arms down, hip helper joints, a forearm roll joint and no fingers; an Unreal-mannequin-like
``pelvis/upperarm_l`` skeleton, Z up, with twist bones beside the limbs; and GENEA's and SMPL-X's
own skeletons. They are the project's test skeletons, not any vendor's files::

    cospeech synthetic --character mixamo -o character.bvh
"""

from __future__ import annotations

from collections.abc import Callable
from os import PathLike

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import ConfigError
from cospeech.motion.genea import genea_skeleton
from cospeech.motion.skeleton import Motion, Skeleton

__all__ = ["EXAMPLE_CHARACTERS", "example_character", "write_example_character"]

_FINGERS = ("Thumb", "Index", "Middle", "Ring", "Pinky")
_POSITIONS = ("Xposition", "Yposition", "Zposition")


class _Builder:
    """Joints in GENEA's frame (Y up, facing +Z, left +X, centimetres), transformed at the end."""

    def __init__(self) -> None:
        self.names: list[str] = []
        self.parents: list[int] = []
        self.offsets: list[NDArray[np.float64]] = []
        self.sides: list[float] = []  # +1 left arm, -1 right arm, 0 elsewhere

    def add(
        self, name: str, parent: int, offset: tuple[float, float, float], arm: float = 0.0
    ) -> int:
        self.names.append(name)
        self.parents.append(parent)
        self.offsets.append(np.asarray(offset, dtype=np.float64))
        self.sides.append(arm)
        return len(self.names) - 1

    def skeleton(
        self,
        order: str,
        arm_drop: float = 0.0,
        up_z: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
        units: float = 1.0,
    ) -> Skeleton:
        offsets = np.asarray(self.offsets)
        for j, side in enumerate(self.sides):  # the arms' rest pose: turned down about Z
            if side:
                angle = -side * np.radians(arm_drop)
                c, s = np.cos(angle), np.sin(angle)
                offsets[j] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ offsets[j]
        if up_z is not None:
            offsets = np.asarray([up_z(o) for o in offsets])
        offsets = offsets * units + 0.0  # no -0 in the file
        rotations = tuple(f"{axis}rotation" for axis in order)
        channels = tuple((*_POSITIONS, *rotations) if p < 0 else rotations for p in self.parents)
        children = set(self.parents)
        ends = tuple((j, (0.0, 0.0, 0.0)) for j in range(len(self.names)) if j not in children)
        return Skeleton(tuple(self.names), np.asarray(self.parents), offsets, channels, ends)


def _humanoid(
    b: _Builder,
    name: Callable[[str, str], str],
    spine: int,
    neck: int,
    fingers: tuple[str, ...],
    segments: int,
    top: int = -1,
    helpers: frozenset[str] = frozenset(),
    pelvis: float = 95.0,
) -> None:
    """The body: ``name(part, side)`` spells each joint (side ``""``, ``"L"`` or ``"R"``).

    ``top`` is a joint above the hips (-1: none), ``pelvis`` the hips' height above it.
    """
    hips = b.add(name("Hips", ""), top, (0.0, pelvis, 0.0))
    above = hips
    for k in range(spine):
        above = b.add(name(f"Spine{k}", ""), above, (0.0, 40.0 / spine if k else 5.0, 0.0))
    chest = above
    for k in range(neck):
        above = b.add(name(f"Neck{k}", ""), above, (0.0, (12.0 if k == 0 else 4.0), 1.0))
    head = b.add(name("Head", ""), above, (0.0, 10.0, 0.0))
    if "HeadEnd" in helpers:
        b.add(name("HeadEnd", ""), head, (0.0, 18.0, 0.0))
    for side, sign in (("L", 1.0), ("R", -1.0)):
        clavicle = b.add(name("Shoulder", side), chest, (sign * 3.0, 8.0, 0.0))
        arm = b.add(name("Arm", side), clavicle, (sign * 15.0, 0.0, 0.0), sign)
        if "ArmTwist" in helpers:  # beside the forearm, as Unreal's twist bones
            b.add(name("ArmTwist", side), arm, (sign * 14.0, 0.0, 0.0), sign)
        forearm = b.add(name("ForeArm", side), arm, (sign * 28.0, 0.0, 0.0), sign)
        parent = forearm
        if "ForeArmRoll" in helpers:  # in the chain, as CMU's exports
            parent = b.add(name("ForeArmRoll", side), forearm, (sign * 12.0, 0.0, 0.0), sign)
        hand = b.add(
            name("Hand", side),
            parent,
            (sign * (13.0 if parent != forearm else 25.0), 0.0, 0.0),
            sign,
        )
        for finger in fingers:
            spread = 2.0 - _FINGERS.index(finger)
            above = hand
            for seg in range(1, segments + 1):
                offset = (sign * 3.0, -0.5, spread * 1.2) if seg == 1 else (sign * 2.5, 0.0, 0.0)
                above = b.add(name(f"{finger}{seg}", side), above, offset, sign)
    for side, sign in (("L", 1.0), ("R", -1.0)):
        parent = hips
        if "HipJoint" in helpers:
            parent = b.add(name("HipJoint", side), hips, (sign * 4.0, -2.0, 0.0))
        upleg = b.add(
            name("UpLeg", side), parent, (sign * (5.0 if parent != hips else 9.0), -3.0, 0.0)
        )
        leg = b.add(name("Leg", side), upleg, (0.0, -43.0, 0.0))
        foot = b.add(name("Foot", side), leg, (0.0, -42.0, 0.0))
        b.add(name("Toe", side), foot, (0.0, -6.0, 12.0))


def _mixamo() -> Skeleton:
    def name(part: str, side: str) -> str:
        s = {"L": "Left", "R": "Right", "": ""}[side]
        plain = {"Hips": "Hips", "Head": "Head", "HeadEnd": "HeadTop_End", "Toe": f"{s}ToeBase"}
        if part.startswith("Spine"):
            k = int(part[5:])
            return f"mixamorig:Spine{k if k else ''}"
        if part.startswith("Neck"):
            return "mixamorig:Neck"
        if part[:-1] in _FINGERS:
            return f"mixamorig:{s}Hand{part}"
        return "mixamorig:" + plain.get(part, f"{s}{part}")

    b = _Builder()
    _humanoid(
        b, name, spine=3, neck=1, fingers=_FINGERS, segments=4, helpers=frozenset({"HeadEnd"})
    )
    return b.skeleton("ZYX", arm_drop=45.0)


def _z_up_facing_minus_y(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([v[0], -v[2], v[1]])


def _biped() -> Skeleton:
    def name(part: str, side: str) -> str:
        s = f" {side}" if side else ""
        if part.startswith("Spine"):
            k = int(part[5:])
            return f"Bip01 Spine{k if k else ''}"
        if part[:-1] in _FINGERS:
            n, seg = _FINGERS.index(part[:-1]), int(part[-1])
            return f"Bip01{s} Finger{n}{'' if seg == 1 else seg - 1}"
        spelled = {
            "Hips": "Pelvis", "Neck0": "Neck", "HeadEnd": "HeadNub", "Shoulder": "Clavicle",
            "Arm": "UpperArm", "ForeArm": "Forearm", "UpLeg": "Thigh", "Leg": "Calf",
            "Toe": "Toe0",
        }  # fmt: skip
        return f"Bip01{s} {spelled.get(part, part)}"

    b = _Builder()
    root = b.add("Bip01", -1, (0.0, 95.0, 0.0))
    _humanoid(
        b,
        name,
        spine=3,
        neck=1,
        fingers=("Thumb", "Index"),
        segments=3,
        top=root,
        helpers=frozenset({"HeadEnd"}),
        pelvis=0.0,
    )
    return b.skeleton("XYZ", up_z=_z_up_facing_minus_y, units=1 / 2.54)


def _plain() -> Skeleton:
    def name(part: str, side: str) -> str:
        s = {"L": "Left", "R": "Right", "": ""}[side]
        if part == "HipJoint":
            return f"{side}HipJoint"
        if part.startswith("Spine"):
            return ("LowerBack", "Spine", "Spine1")[int(part[5:])]
        if part.startswith("Neck"):
            return "Neck" if part == "Neck0" else "Neck1"
        return {"Toe": f"{s}ToeBase"}.get(part, f"{s}{part}")

    b = _Builder()
    _humanoid(
        b,
        name,
        spine=3,
        neck=2,
        fingers=(),
        segments=0,
        helpers=frozenset({"HipJoint", "ForeArmRoll"}),
    )
    return b.skeleton("YXZ", arm_drop=85.0, units=0.01)


def _z_up_facing_plus_y(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.array([-v[0], v[2], v[1]])


def _unreal() -> Skeleton:
    def name(part: str, side: str) -> str:
        s = f"_{side.lower()}" if side else ""
        if part.startswith("Spine"):
            return f"spine_0{int(part[5:]) + 1}"
        if part.startswith("Neck"):
            return "neck_01"
        if part[:-1] in _FINGERS:
            return f"{part[:-1].lower()}_0{part[-1]}{s}"
        spelled = {
            "Hips": "pelvis", "Head": "head", "Shoulder": "clavicle", "Arm": "upperarm",
            "ArmTwist": "upperarm_twist_01", "ForeArm": "lowerarm", "Hand": "hand",
            "UpLeg": "thigh", "Leg": "calf", "Foot": "foot", "Toe": "ball",
        }  # fmt: skip
        return f"{spelled[part]}{s}"

    b = _Builder()
    root = b.add("root", -1, (0.0, 0.0, 0.0))
    _humanoid(
        b,
        name,
        spine=5,
        neck=1,
        fingers=_FINGERS,
        segments=3,
        top=root,
        helpers=frozenset({"ArmTwist"}),
    )
    return b.skeleton("ZXY", up_z=_z_up_facing_plus_y)  # the root on the floor


def _smplx() -> Skeleton:
    from cospeech.motion.smplx.convert import bvh_skeleton
    from cospeech.motion.smplx.synthetic import synthetic_rest_joints

    return bvh_skeleton(synthetic_rest_joints())


#: Name -> a function building its skeleton.
EXAMPLE_CHARACTERS: dict[str, Callable[[], Skeleton]] = {
    "genea": genea_skeleton,
    "smplx": _smplx,
    "mixamo": _mixamo,
    "biped": _biped,
    "plain": _plain,
    "unreal": _unreal,
}


def example_character(name: str) -> Skeleton:
    """The skeleton of an :data:`EXAMPLE_CHARACTERS` entry.

    Raises:
        ConfigError: No example of that name.
    """
    try:
        return EXAMPLE_CHARACTERS[name]()
    except KeyError:
        raise ConfigError(
            f"no example character {name!r}; expected one of {', '.join(EXAMPLE_CHARACTERS)}"
        ) from None


def write_example_character(name: str, path: str | PathLike[str], fps: float = 30.0) -> Skeleton:
    """Writes an example character as a one-frame BVH of its rest pose; returns its skeleton."""
    skeleton = example_character(name)
    Motion(skeleton, skeleton.rest_channels()[None], 1.0 / fps).to_bvh(path)
    return skeleton
