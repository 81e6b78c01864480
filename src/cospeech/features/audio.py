"""Spectral speech features with librosa: log-mel spectrogram and MFCC (the seed's settings)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from cospeech.data.clip import Clip
from cospeech.features.base import (
    FEATURES,
    FeatureExtractor,
    StreamableExtractor,
    check_size,
    frame_hop,
)

__all__ = ["LogMelExtractor", "MFCCExtractor", "mel_basis", "preload_librosa"]


def preload_librosa() -> None:
    """Compiles librosa's numba gufuncs in this process, before it starts others.

    librosa compiles its gufuncs (``guvectorize``) when the modules defining them are first
    imported, and caches them beside its sources. Processes doing that at the same time can
    leave a mismatched pair of cache files (numba/numba#10128), after which librosa's peak
    picking (onsets) crashes with SIGSEGV in every later process. Compiled here first, forked
    workers inherit the functions and spawned ones find a complete cache.

    ``import librosa`` alone is not enough: it loads its submodules lazily, so the modules that
    define gufuncs are named here.
    """
    import librosa.beat
    import librosa.core.audio
    import librosa.core.pitch
    import librosa.onset
    import librosa.util.utils  # noqa: F401


@lru_cache(maxsize=8)
def mel_basis(sample_rate: int, n_fft: int, n_mels: int) -> NDArray[np.float32]:
    """Librosa's mel filter bank ``(n_mels, 1 + n_fft // 2)``, built once per size."""
    import librosa

    return np.asarray(
        librosa.filters.mel(sr=sample_rate, n_fft=n_fft, n_mels=n_mels), dtype=np.float32
    )


def spectral_sizes(part: str, n_mels: int, n_fft: int) -> tuple[int, int]:
    """Checked mel-band count and FFT size (a mel filter bank is ``n_mels x (n_fft/2 + 1)``).

    Raises:
        FeatureError: Naming the extractor and the argument.
    """
    return check_size(part, "n_mels", n_mels, 1, 1024), check_size(part, "n_fft", n_fft, 16, 2**16)


def _hop(clip: Clip) -> int:
    return frame_hop(clip.sample_rate, clip.fps)


@FEATURES.register("log_mel")
class LogMelExtractor(StreamableExtractor):
    """``log(mel power + 1e-10)``: librosa's mel spectrogram, centred frames, one per 1/fps s.

    Streamable: frame ``k`` reads the ``n_fft`` samples centred on ``k * hop`` (the look-ahead
    is half the window: 46 ms at the preset's 4096 samples at 44.1 kHz).

    Args:
        n_mels: Mel bands (64 in the preset).
        n_fft: FFT size and window length (4096 in the preset).
    """

    group = "mel"

    def __init__(self, n_mels: int = 64, n_fft: int = 4096) -> None:
        self.n_mels, self.n_fft = spectral_sizes("log_mel", n_mels, n_fft)

    @property
    def dim(self) -> int:  # noqa: D102
        return self.n_mels

    def extract(self, clip: Clip) -> NDArray[np.floating]:  # noqa: D102
        import librosa

        power = librosa.feature.melspectrogram(
            y=clip.audio,
            sr=clip.sample_rate,
            n_fft=self.n_fft,
            hop_length=_hop(clip),
            n_mels=self.n_mels,
        )
        log_power: NDArray[np.floating] = np.log(np.abs(power) + 1e-10).T
        return log_power

    def reach(self, sample_rate: int, hop: int) -> tuple[int, int]:  # noqa: D102
        return self.n_fft // 2, self.n_fft - self.n_fft // 2

    def extract_span(  # noqa: D102
        self, audio: NDArray[np.float32], first: int, count: int, clip: Clip
    ) -> NDArray[np.floating]:
        import librosa

        # Uncentred frames of the span are the centred frames of the clip (the same samples,
        # the same window and FFT per frame), and the power goes through the mel bank as
        # melspectrogram's does, with the bank built once (a millisecond a chunk otherwise):
        # extract()'s values to rounding.
        spectrum = librosa.stft(audio, n_fft=self.n_fft, hop_length=_hop(clip), center=False)
        basis = mel_basis(clip.sample_rate, self.n_fft, self.n_mels)
        power = np.einsum("...ft,mf->...mt", np.abs(spectrum) ** 2, basis, optimize=True)
        log_power: NDArray[np.floating] = np.log(np.abs(power) + 1e-10).T
        return log_power[:count]


@FEATURES.register("mfcc")
class MFCCExtractor(FeatureExtractor):
    """librosa's MFCC over a mel spectrogram of the same frames as :class:`LogMelExtractor`.

    Args:
        n_mfcc: Coefficients (40 in the preset).
        n_mels: Mel bands they are computed from (64).
        n_fft: FFT size (4096).
    """

    group = "mfcc"

    def __init__(self, n_mfcc: int = 40, n_mels: int = 64, n_fft: int = 4096) -> None:
        self.n_mels, self.n_fft = spectral_sizes("mfcc", n_mels, n_fft)
        self.n_mfcc = check_size("mfcc", "n_mfcc", n_mfcc, 1, n_mels)

    @property
    def dim(self) -> int:  # noqa: D102
        return self.n_mfcc

    def extract(self, clip: Clip) -> NDArray[np.floating]:  # noqa: D102
        import librosa

        mfcc = librosa.feature.mfcc(
            y=clip.audio,
            sr=clip.sample_rate,
            n_mfcc=self.n_mfcc,
            n_fft=self.n_fft,
            hop_length=_hop(clip),
            n_mels=self.n_mels,
        )
        coefficients: NDArray[np.floating] = mfcc.T
        return coefficients
