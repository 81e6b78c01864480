"""Prosody from each frame's own samples (intensity and YIN pitch): streamable, for live speech.

The preset's prosody (:class:`~cospeech.features.ProsodyExtractor`) is Praat's: its pitch is
the best path through the whole recording's candidates, so a frame's value can change with
audio seconds later, and live speech cannot wait for the end. Here every frame is computed
from the ``n_fft`` samples around it and those of the frame before (for the derivatives), the
same four columns in the same units.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cospeech.data.clip import Clip
from cospeech.features.base import (
    FEATURES,
    FeatureError,
    StreamableExtractor,
    check_size,
    frame_hop,
)
from cospeech.features.prosody import ProsodyColumns

__all__ = ["FrameProsodyExtractor"]


@FEATURES.register("frame_prosody")
class FrameProsodyExtractor(StreamableExtractor, ProsodyColumns):
    """Energy, its derivative, pitch, its derivative, each frame from its own window.

    Energy is the Hann-windowed intensity in dB (re 2e-5, as Praat's), ``max(log(dB) - 3, 0)``;
    pitch is librosa's YIN, ``max(log(f0 + 1) - 4, 0)``, and 0 where the window is quieter than
    ``silence_db`` dB below full scale (YIN names a pitch for every frame, silence too). The
    derivatives are per millisecond from the frame before (0 on the first), as the seed's.

    Args:
        n_fft: Window, samples (2048: 46 ms at 44.1 kHz; it must hold two periods of ``fmin``).
        fmin: Lowest pitch, Hz (75).
        fmax: Highest pitch, Hz (600).
        silence_db: RMS level below which a frame is unvoiced, dBFS (-50).
    """

    def __init__(
        self, n_fft: int = 2048, fmin: float = 75.0, fmax: float = 600.0, silence_db: float = -50.0
    ) -> None:
        self.n_fft = check_size("frame_prosody", "n_fft", n_fft, 64, 2**16)
        if not 0 < fmin < fmax:
            raise FeatureError(f"frame_prosody: need 0 < fmin < fmax, got {fmin}, {fmax}")
        self.fmin, self.fmax, self.silence_db = float(fmin), float(fmax), float(silence_db)

    def reach(self, sample_rate: int, hop: int) -> tuple[int, int]:  # noqa: D102
        return self.n_fft // 2 + hop, self.n_fft - self.n_fft // 2  # and the frame before

    def extract_span(  # noqa: D102
        self, audio: NDArray[np.float32], first: int, count: int, clip: Clip
    ) -> NDArray[np.floating]:
        import librosa

        if 2 * clip.sample_rate / self.fmin >= self.n_fft:
            raise FeatureError(
                f"frame_prosody: n_fft {self.n_fft} holds less than two periods of fmin "
                f"{self.fmin:g} Hz at {clip.sample_rate} Hz; raise n_fft or fmin"
            )
        hop = frame_hop(clip.sample_rate, clip.fps)
        samples = audio.astype(np.float64)  # count * hop + n_fft: the frame before, then ours
        windows = librosa.util.frame(samples, frame_length=self.n_fft, hop_length=hop)
        hann = np.hanning(self.n_fft + 2)[1:-1, None]
        power = (windows**2 * hann).sum(0) / hann.sum()
        decibels = 10 * np.log10(np.maximum(power / 4e-10, 1e-30))
        energy = np.maximum(np.log(np.maximum(decibels, np.finfo(np.float64).eps)) - 3, 0)
        f0 = librosa.yin(
            samples,
            fmin=self.fmin,
            fmax=self.fmax,
            sr=clip.sample_rate,
            frame_length=self.n_fft,
            hop_length=hop,
            center=False,
        )
        voiced = 10 * np.log10(np.maximum(power, 1e-30)) > self.silence_db
        pitch = np.where(voiced, np.maximum(np.log(f0 + 1) - 4, 0), 0.0)
        step_ms = 1000 / clip.fps
        out = np.empty((count, 4))
        for column, values in ((0, energy), (2, pitch)):
            out[:, column] = values[1:]
            out[:, column + 1] = np.diff(values) / step_ms
        if first == 0:
            out[0, [1, 3]] = 0.0
        return out
