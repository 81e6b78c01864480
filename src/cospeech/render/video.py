"""Writing rendered frames: a PNG contact sheet, an animated GIF, an MP4 with the speech.

Every writer goes through :func:`cospeech.atomic.atomic_path`, so an interrupted render leaves no
half-written file. MP4 frames are piped raw into the ffmpeg binary that the ``imageio-ffmpeg``
wheel ships (no system ffmpeg needed), H.264 + AAC, which every player and editor reads.
"""

from __future__ import annotations

import subprocess
from collections.abc import Iterable, Sequence
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from cospeech.atomic import atomic_path
from cospeech.errors import ConfigError

__all__ = ["ffmpeg_executable", "tile", "write_gif", "write_mp4", "write_png"]


def ffmpeg_executable() -> str:
    """The ffmpeg binary of the ``imageio-ffmpeg`` wheel.

    Raises:
        ConfigError: The package is not installed.
    """
    try:
        import imageio_ffmpeg  # type: ignore[import-untyped]
    except ImportError:
        raise ConfigError(
            "writing MP4 needs imageio-ffmpeg: pip install 'cospeech[render]'"
        ) from None
    return str(imageio_ffmpeg.get_ffmpeg_exe())


def tile(images: Sequence[NDArray[np.uint8]], columns: int) -> NDArray[np.uint8]:
    """Equal-sized ``(H, W, 3)`` images in a grid of ``columns``, white where the grid is short."""
    h, w, _ = images[0].shape
    rows = -(-len(images) // columns)
    sheet = np.full((rows * h, min(columns, len(images)) * w, 3), 255, np.uint8)
    for i, im in enumerate(images):
        r, c = divmod(i, columns)
        sheet[r * h : (r + 1) * h, c * w : (c + 1) * w] = im
    return sheet


def write_png(image: NDArray[np.uint8], path: str | PathLike[str]) -> None:
    """Writes one RGB image as PNG."""
    from PIL import Image

    with atomic_path(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG")


def write_gif(frames: Iterable[NDArray[np.uint8]], path: str | PathLike[str], fps: float) -> int:
    """Writes an endlessly looping GIF; returns the number of frames.

    Frames are reduced to a 64-colour palette as they come, so memory stays small.
    """
    from PIL import Image

    images = [Image.fromarray(f).quantize(64) for f in frames]
    if not images:
        raise ConfigError("nothing to write: no frames")
    with atomic_path(path) as tmp:
        images[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=round(1000 / fps),
            loop=0,
        )
    return len(images)


def write_mp4(
    frames: Iterable[NDArray[np.uint8]],
    path: str | PathLike[str],
    fps: float,
    size: tuple[int, int],
    audio: str | PathLike[str] | None = None,
    audio_start: float = 0.0,
    audio_duration: float | None = None,
) -> int:
    """Encodes frames as H.264 MP4, with ``audio`` from ``audio_start`` s muxed in as AAC.

    Args:
        frames: ``(H, W, 3)`` uint8 frames, ``size == (H, W)``, both even.
        path: The ``.mp4`` file.
        fps: Frame rate.
        size: ``(height, width)``.
        audio: A sound file to mux in.
        audio_start: Offset into the audio, seconds.
        audio_duration: Length of audio to use (the video's length), seconds; all by default.

    Returns:
        The number of frames written.
    """
    h, w = size
    exe = ffmpeg_executable()
    with atomic_path(path) as tmp:
        cmd = [exe, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24"]
        cmd += ["-s", f"{w}x{h}", "-r", f"{fps:g}", "-i", "-"]
        if audio is not None:
            # The audio is cut to the video's length rather than the video to the audio's
            # (-shortest), so the video keeps every frame.
            cmd += ["-ss", f"{audio_start:.6f}"]
            if audio_duration is not None:
                cmd += ["-t", f"{audio_duration:.6f}"]
            cmd += ["-i", str(audio), "-map", "0:v", "-map", "1:a", "-c:a", "aac", "-b:a", "128k"]
        cmd += ["-c:v", "libx264", "-preset", "veryfast", "-crf", "23", "-pix_fmt", "yuv420p"]
        cmd += ["-movflags", "+faststart", "-f", "mp4", str(tmp)]
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        assert proc.stdin is not None and proc.stderr is not None
        count = 0
        try:
            for frame in frames:
                if frame.shape != (h, w, 3):
                    raise ConfigError(f"frame {count} is {frame.shape}, expected {(h, w, 3)}")
                proc.stdin.write(np.ascontiguousarray(frame, np.uint8).tobytes())
                count += 1
        except BrokenPipeError:
            pass  # ffmpeg stopped early; its message is read below
        finally:
            proc.stdin.close()
            err = proc.stderr.read().decode(errors="replace")
            code = proc.wait()
        if code != 0:
            raise ConfigError(f"ffmpeg failed writing {Path(path).name}: {err.strip()[-500:]}")
    return count
