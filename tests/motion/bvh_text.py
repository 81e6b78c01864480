"""Writes BVH text by hand for tests, independently of cospeech's writer."""

from __future__ import annotations

import numpy as np


def bvh_text(
    joints: list[tuple[str, int, tuple[float, float, float], list[str]]],
    ends: dict[int, tuple[float, float, float]],
    frames: np.ndarray,
    frame_time: float = 1 / 30,
    *,
    newline: str = "\n",
    indent: str = "\t",
    end_site: str = "End Site",
    blank_lines: bool = False,
    number: str = "{:.6f}",
    sep: str = " ",
) -> str:
    """joints: (name, parent index, offset, channels) in depth-first order."""
    children: dict[int, list[int]] = {}
    for j, (_, parent, _, _) in enumerate(joints):
        children.setdefault(parent, []).append(j)
    lines = ["HIERARCHY"]

    def emit(j: int, depth: int) -> None:
        name, parent, offset, channels = joints[j]
        pad = indent * depth
        lines.append(f"{pad}{'ROOT' if parent < 0 else 'JOINT'} {name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}{indent}OFFSET {' '.join(number.format(float(v)) for v in offset)}")
        lines.append(f"{pad}{indent}CHANNELS {len(channels)} {' '.join(channels)}".rstrip())
        if blank_lines:
            lines.append("")
        for c in children.get(j, []):
            emit(c, depth + 1)
        if j in ends:
            lines.append(f"{pad}{indent}{end_site}")
            lines.append(f"{pad}{indent}{{")
            lines.append(
                f"{pad}{indent * 2}OFFSET {' '.join(number.format(float(v)) for v in ends[j])}"
            )
            lines.append(f"{pad}{indent}}}")
        lines.append(f"{pad}}}")

    for root in children.get(-1, []):
        emit(root, 0)
    lines += ["MOTION", f"Frames: {len(frames)}", f"Frame Time: {frame_time!r}"]
    if blank_lines:
        lines.append("")
    for row in frames:
        lines.append(sep.join(number.format(float(v)) for v in row))
        if blank_lines:
            lines.append("")
    return newline.join(lines) + newline
