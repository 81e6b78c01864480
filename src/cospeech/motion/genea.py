"""The GENEA Challenge 2022 joint sets and a synthetic GENEA-like skeleton.

The joint lists are the paper's Table 1 (Chang, Zhang & Kapadia, ICMI 2022) in the column
order the seed's pymo pipeline produced: the depth-first order of the export, reversed (pymo
prepends each joint's exp-map columns), with the root translation last. Keeping that order
is what lets the seed's trained weights be used as they are.
"""

from __future__ import annotations

import numpy as np

from cospeech.motion.skeleton import Skeleton

__all__ = [
    "GENEA2022_FULL_BODY",
    "GENEA2022_ROOT",
    "GENEA2022_UPPER_BODY",
    "GENEA_CHANNELS",
    "genea_skeleton",
]

#: The 6 channels of every joint in the GENEA 2022 export.
GENEA_CHANNELS: tuple[str, ...] = (
    "Xposition",
    "Yposition",
    "Zposition",
    "Zrotation",
    "Xrotation",
    "Yrotation",
)

#: Joint whose position channels are the full-body preset's root translation.
GENEA2022_ROOT = "body_world"

_ARM = ("wrist", "wrist_twist", "forearm", "arm_twist", "arm", "shoulder")
_SPINE = ("b_head", "b_neck0", "b_spine3", "b_spine2", "b_spine1", "b_spine0", "b_root")

#: The 19 upper-body joints (57 exp-map channels), in the seed's column order.
GENEA2022_UPPER_BODY: tuple[str, ...] = (
    *(f"b_l_{j}" for j in _ARM),
    *(f"b_r_{j}" for j in _ARM),
    *_SPINE,
)

#: The 25 full-body joints (75 exp-map channels, + 3 root translation = 78), seed column order.
GENEA2022_FULL_BODY: tuple[str, ...] = (
    *(f"b_{s}_{j}" for s in "lr" for j in ("foot", "leg", "upleg")),
    *GENEA2022_UPPER_BODY,
)


def genea_skeleton() -> Skeleton:
    """A synthetic skeleton with the joint names and layout of the GENEA 2022 export.

    83 joints, all with :data:`GENEA_CHANNELS`: ``body_world`` -> ``b_root`` -> spine, neck and
    head; arms with twist joints and five four-joint fingers (plus tip joints) per hand; legs with
    foot twist and toes. Y is up, the character faces +Z, right is -X, units are centimetres. The
    offsets are plausible human proportions, not the capture subject's.
    """
    names: list[str] = []
    parents: list[int] = []
    offsets: list[tuple[float, float, float]] = []
    ends: list[tuple[int, tuple[float, float, float]]] = []

    def add(name: str, parent: int, offset: tuple[float, float, float]) -> int:
        names.append(name)
        parents.append(parent)
        offsets.append(offset)
        return len(names) - 1

    def chain(
        parent: int,
        links: list[tuple[str, tuple[float, float, float]]],
        tip: tuple[float, float, float],
    ) -> int:
        for name, off in links:
            parent = add(name, parent, off)
        ends.append((parent, tip))
        return parent

    world = add("body_world", -1, (0.0, 0.0, 0.0))
    root = add("b_root", world, (0.0, 95.0, 0.0))
    spine = chain(
        root, [(f"b_spine{i}", (0.0, 10.0 if i else 5.0, 0.0)) for i in range(4)], (0.0, 0.0, 0.0)
    )
    ends.pop()  # the spine continues into the neck and arms
    chain(
        spine,
        [
            ("b_neck0", (0.0, 12.0, 1.0)),
            ("b_head", (0.0, 10.0, 0.0)),
            ("b_head_null", (0.0, 18.0, 0.0)),
        ],
        (0.0, 2.0, 0.0),
    )
    for side, sign in (("r", -1.0), ("l", 1.0)):
        wrist = chain(
            spine,
            [
                (f"b_{side}_shoulder", (sign * 3.0, 8.0, 0.0)),
                (f"b_{side}_arm", (sign * 15.0, 0.0, 0.0)),
                (f"b_{side}_arm_twist", (sign * 14.0, 0.0, 0.0)),
                (f"b_{side}_forearm", (sign * 14.0, 0.0, 0.0)),
                (f"b_{side}_wrist_twist", (sign * 12.0, 0.0, 0.0)),
                (f"b_{side}_wrist", (sign * 12.0, 0.0, 0.0)),
            ],
            (0.0, 0.0, 0.0),
        )
        ends.pop()
        for k, finger in enumerate(("thumb", "index", "middle", "ring", "pinky")):
            spread = 2.0 - k  # thumb forward (+Z), pinky back
            chain(
                wrist,
                [
                    (f"b_{side}_{finger}0", (sign * 2.0, -0.5, spread * 1.2)),
                    (f"b_{side}_{finger}1", (sign * (3.0 if k else 2.0), 0.0, spread * 0.3)),
                    (f"b_{side}_{finger}2", (sign * 2.5, 0.0, 0.0)),
                    (f"b_{side}_{finger}3", (sign * 2.0, 0.0, 0.0)),
                    (f"b_{side}_{finger}_null", (sign * 1.5, 0.0, 0.0)),
                ],
                (sign * 0.5, 0.0, 0.0),
            )
    for side, sign in (("r", -1.0), ("l", 1.0)):
        chain(
            root,
            [
                (f"b_{side}_upleg", (sign * 9.0, -5.0, 0.0)),
                (f"b_{side}_leg", (0.0, -43.0, 0.0)),
                (f"b_{side}_foot_twist", (0.0, -22.0, 0.0)),
                (f"b_{side}_foot", (0.0, -21.0, 0.0)),
                (f"b_{side}_toe", (0.0, -6.0, 12.0)),
                (f"b_{side}_toe_null", (0.0, 0.0, 6.0)),
            ],
            (0.0, 0.0, 2.0),
        )
    return Skeleton(
        names=tuple(names),
        parents=np.asarray(parents),
        offsets=np.asarray(offsets),
        channels=tuple(GENEA_CHANNELS for _ in names),
        end_sites=tuple(ends),
    )
