"""``BVHStreamWriter``: BVH frames written as they are generated, the file valid after each."""

from __future__ import annotations

from typing import BinaryIO

import numpy as np
from numpy.typing import NDArray

from cospeech.motion.bvh import bvh_header, format_frames
from cospeech.motion.skeleton import Skeleton

__all__ = ["BVHStreamWriter"]

# Digits of the frame count, zero-padded so that it is rewritten in place: 10 hold 10 years
# at 30 fps.
_COUNT_DIGITS = 10


class BVHStreamWriter:
    """Appends frames to a BVH on ``out``, keeping its ``Frames:`` count true after each append.

    On a seekable file the count is written zero-padded and rewritten in place after the frame
    lines, so between two appends the file is a valid BVH of the frames so far (a reader that
    falls within an append may see the new lines before their count). A pipe cannot be
    rewound: there the header goes out without its ``Frames:`` line (the count is not known
    until the end) and each frame line follows as it is decided, the form live motion-capture
    streams take.

    Args:
        out: An open binary file or pipe.
        skeleton: The motion's skeleton.
        frame_time: Seconds per frame.
        precision: Decimals of frame values.
    """

    def __init__(
        self, out: BinaryIO, skeleton: Skeleton, frame_time: float, precision: int | None = 6
    ) -> None:
        self.out, self.precision, self.frames = out, precision, 0
        try:
            self.seekable = out.seekable()
        except (AttributeError, OSError, ValueError):
            self.seekable = False
        count = "0" * _COUNT_DIGITS if self.seekable else None
        header = bvh_header(skeleton, count, frame_time).encode()
        self._count_at: int | None = None
        if self.seekable:
            line = header.index(b"\nFrames: ") + len(b"\nFrames: ")
            self._count_at = out.tell() + line
        out.write(header)
        out.flush()

    def write(self, channels: NDArray[np.floating]) -> None:
        """Appends ``(n, C)`` frames (BVH channel values) and brings the count up to date."""
        if not len(channels):
            return
        self.out.write(format_frames(np.asarray(channels, np.float64), self.precision).encode())
        self.frames += len(channels)
        if self._count_at is not None:
            end = self.out.tell()
            self.out.seek(self._count_at)
            self.out.write(f"{self.frames:0{_COUNT_DIGITS}d}".encode())
            self.out.seek(end)
        self.out.flush()
