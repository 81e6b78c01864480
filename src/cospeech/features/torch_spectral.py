"""Log-mel and MFCC in torch: batched, on the GPU when there is one, equal to the librosa ones.

Written with ``torch.stft`` and librosa's own mel filterbank rather than torchaudio: torchaudio's
last release pins an old torch, and these few lines reproduce librosa's conventions (centred
frames with zero padding, periodic Hann window, Slaney mel filters, ``power_to_db`` with an
80 dB floor per clip, orthonormal DCT-II) exactly, so the two extractors are interchangeable.
The STFT and mel power are computed in float64: on the reference clip
log-mel is within 2e-6 of librosa's and MFCC within 4e-5 (``tests/features/test_torch_spectral.py``
asserts 1e-5 and 1e-4; in float32 the gaps were 1e-3, in the quietest bands, where the log
magnifies rounding).
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from cospeech.data.clip import Clip
from cospeech.features.audio import mel_basis, spectral_sizes
from cospeech.features.base import FEATURES, FeatureError, FeatureExtractor, check_size

__all__ = ["TorchLogMelExtractor", "TorchMFCCExtractor"]


@lru_cache(maxsize=8)
def _dct_matrix(n_mels: int, n_mfcc: int) -> NDArray[np.float32]:
    from scipy.fft import dct

    return np.asarray(dct(np.eye(n_mels), type=2, norm="ortho", axis=0)[:n_mfcc], dtype=np.float32)


class _TorchSpectral(FeatureExtractor):
    """Shared STFT -> mel power of a batch; subclasses finish the features."""

    def __init__(self, n_mels: int = 64, n_fft: int = 4096, device: str | None = None) -> None:
        self.n_mels, self.n_fft = spectral_sizes(type(self).__name__, n_mels, n_fft)
        self.device = torch.device(device or ("cuda" if torch.cuda.is_available() else "cpu"))

    def mel_power(self, audio: torch.Tensor, sample_rate: int, fps: float) -> torch.Tensor:
        """``(B, n_samples)`` -> ``(B, n_mels, frames)`` mel power, as librosa's, in float64.

        Float64 because the quiet bands' power is far below the FFT's float32 rounding of a
        frame's loudest bins: in float32 two calls on the same clip could differ there by 1e-3
        after the log (the CPU FFT's threading is not reproducible), and features must not.
        """
        hop = int(1 / fps * sample_rate)
        audio = audio.double()
        window = torch.hann_window(
            self.n_fft, periodic=True, dtype=audio.dtype, device=audio.device
        )
        spectrum = torch.stft(
            audio,
            self.n_fft,
            hop_length=hop,
            window=window,
            center=True,
            pad_mode="constant",
            return_complex=True,
        )
        basis = torch.from_numpy(mel_basis(sample_rate, self.n_fft, self.n_mels)).to(audio)
        return torch.matmul(basis, spectrum.abs() ** 2)

    @abstractmethod
    def finish(self, power: torch.Tensor) -> torch.Tensor:
        """``(B, n_mels, frames)`` mel power -> ``(B, frames, dim)`` features (its dtype)."""

    def extract(self, clip: Clip) -> NDArray[np.floating[Any]]:
        return self.extract_batch([clip])[0]

    def extract_batch(self, clips: Sequence[Clip]) -> list[NDArray[np.float32]]:
        """Features of several clips in one pass (same sample rate), each ``(its frames, dim)``."""
        rates = {c.sample_rate for c in clips}
        if len(rates) != 1:
            raise FeatureError(f"a batch needs one sample rate, got {sorted(rates)}")
        lengths = [len(c.audio) for c in clips]
        batch = torch.zeros(len(clips), max(lengths), device=self.device)
        for i, c in enumerate(clips):
            batch[i, : lengths[i]] = torch.from_numpy(c.audio).to(self.device)
        with torch.no_grad():
            features = self.finish(self.mel_power(batch, rates.pop(), clips[0].fps))
        hop = int(1 / clips[0].fps * clips[0].sample_rate)
        # Zero padding past a clip's end leaves its own frames as librosa computes them.
        return [features[i, : 1 + n // hop].float().cpu().numpy() for i, n in enumerate(lengths)]


@FEATURES.register("log_mel_torch")
class TorchLogMelExtractor(_TorchSpectral):
    """:class:`~cospeech.features.LogMelExtractor` in torch (``log(mel power + 1e-10)``).

    Args:
        n_mels: Mel bands.
        n_fft: FFT size.
        device: ``"cuda"``, ``"cpu"``, ...; default the GPU when there is one.
    """

    group = "mel"

    @property
    def dim(self) -> int:  # noqa: D102
        return self.n_mels

    def finish(self, power: torch.Tensor) -> torch.Tensor:  # noqa: D102
        return torch.log(power + 1e-10).transpose(1, 2)


@FEATURES.register("mfcc_torch")
class TorchMFCCExtractor(_TorchSpectral):
    """:class:`~cospeech.features.MFCCExtractor` in torch.

    Args:
        n_mfcc: Coefficients.
        n_mels: Mel bands they come from.
        n_fft: FFT size.
        device: ``"cuda"``, ``"cpu"``, ...; default the GPU when there is one.
    """

    group = "mfcc"

    def __init__(
        self, n_mfcc: int = 40, n_mels: int = 64, n_fft: int = 4096, device: str | None = None
    ) -> None:
        super().__init__(n_mels, n_fft, device)
        self.n_mfcc = check_size(type(self).__name__, "n_mfcc", n_mfcc, 1, n_mels)

    @property
    def dim(self) -> int:  # noqa: D102
        return self.n_mfcc

    def finish(self, power: torch.Tensor) -> torch.Tensor:  # noqa: D102
        # librosa.power_to_db(ref=1, amin=1e-10, top_db=80), the floor per clip
        db = 10.0 * torch.log10(torch.clamp(power, min=1e-10))
        db = torch.maximum(db, db.amax(dim=(1, 2), keepdim=True) - 80.0)
        dct = torch.from_numpy(_dct_matrix(self.n_mels, self.n_mfcc)).to(power)
        return torch.matmul(dct, db).transpose(1, 2)
