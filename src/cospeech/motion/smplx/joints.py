"""The 55 joints of SMPL-X as BEAT2 stores them: names, parents and the groups recipes pick.

The order is the model's (its ``kintree_table``): the 22 body joints, the jaw, the two eyes,
then 15 joints of each hand, left first. ``poses (T, 165)`` in a BEAT2 file is these 55
joints' axis-angle rotations, three numbers each, in this order.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "BODY",
    "EYES",
    "JAW",
    "JOINT_GROUPS",
    "LEFT_HAND",
    "N_JOINTS",
    "RIGHT_HAND",
    "SMPLX_JOINTS",
    "SMPLX_PARENTS",
    "group_joints",
]

_BODY = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2",
    "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar",
    "right_collar", "head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist",
)  # fmt: skip
_FINGERS = ("index", "middle", "pinky", "ring", "thumb")

#: Joint names, as the SMPL-X model's code and the GENEA Leaderboard's BVH converter spell them.
SMPLX_JOINTS: tuple[str, ...] = (
    *_BODY,
    "jaw",
    "left_eye_smplhf",
    "right_eye_smplhf",
    *(
        f"{side}_{finger}{k}"
        for side in ("left", "right")
        for finger in _FINGERS
        for k in (1, 2, 3)
    ),
)
N_JOINTS = len(SMPLX_JOINTS)

_BODY_PARENTS = (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19)


def _parents() -> NDArray[np.int64]:
    parents = [*_BODY_PARENTS, 15, 15, 15]  # jaw and eyes hang from the head
    for wrist in (20, 21):  # each finger: its first joint from the wrist, then a chain
        for _ in _FINGERS:
            first = len(parents)
            parents += [wrist, first, first + 1]
    array = np.asarray(parents, dtype=np.int64)
    array.setflags(write=False)
    return array


#: ``(55,)`` parent of each joint, -1 for the pelvis.
SMPLX_PARENTS: NDArray[np.int64] = _parents()

BODY: tuple[int, ...] = tuple(range(22))
JAW: tuple[int, ...] = (22,)
EYES: tuple[int, ...] = (23, 24)
LEFT_HAND: tuple[int, ...] = tuple(range(25, 40))
RIGHT_HAND: tuple[int, ...] = tuple(range(40, 55))

#: The groups a recipe names (``joints: [body, hands]``).
JOINT_GROUPS: dict[str, tuple[int, ...]] = {
    "body": BODY,
    "jaw": JAW,
    "eyes": EYES,
    "left_hand": LEFT_HAND,
    "right_hand": RIGHT_HAND,
    "hands": LEFT_HAND + RIGHT_HAND,
}


def group_joints(groups: list[str] | tuple[str, ...]) -> tuple[int, ...]:
    """The joints of the named groups, in the model's order, each once.

    Raises:
        ValueError: A group that does not exist (the message lists those that do).
    """
    chosen: set[int] = set()
    for group in groups:
        if group not in JOINT_GROUPS:
            raise ValueError(
                f"no SMPL-X joint group {group!r}; expected some of {sorted(JOINT_GROUPS)}"
            )
        chosen.update(JOINT_GROUPS[group])
    return tuple(sorted(chosen))
