"""Prosody with Praat (parselmouth): intensity and pitch, their derivatives, at the frame rate.

The seed samples Praat's pitch and intensity every ``1/(10 fps)`` s by asking Praat for the value
at each time, one Python call per step. Here the same values come from the analyses' own frames,
interpolated the way Praat's getters interpolate (linear for pitch, Praat's 4-point cubic for
intensity), for all times at once.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from cospeech.data.clip import Clip
from cospeech.features.base import FEATURES, FeatureExtractor

__all__ = ["ProsodyColumns", "ProsodyExtractor", "intensity_at", "pitch_at"]

Array = NDArray[np.float64]


def pitch_at(
    frequency: Array, x1: float, dx: float, xmin: float, xmax: float, times: Array
) -> Array:
    """Praat's "Get value at time" of a Pitch (Hertz, linear), vectorised; nan where unvoiced.

    Linear between the two nearest frames; where the farther one is unvoiced or outside, the
    nearer one's value; undefined where the nearer one is.

    Args:
        frequency: ``(nx,)`` frame frequencies, 0 for unvoiced frames.
        x1: Time of the first frame, seconds.
        dx: Frame step, seconds.
        xmin: Start of the analysed domain.
        xmax: End of the analysed domain.
        times: Query times, seconds.
    """
    f = np.where(frequency > 0, frequency, np.nan)
    nx = len(f)
    index = (times - x1) / dx + 1
    left = np.floor(index).astype(np.int64)
    phase = index - left
    near = np.where(phase < 0.5, left, left + 1)
    far = np.where(phase < 0.5, left + 1, left)
    phase = np.minimum(phase, 1 - phase)
    padded = np.concatenate([[np.nan], f, [np.nan]])  # 1-based, nan outside
    f_near = padded[np.clip(near, 0, nx + 1)]
    f_far = padded[np.clip(far, 0, nx + 1)]
    value = np.where(np.isnan(f_far), f_near, f_near + phase * (f_far - f_near))
    return np.where((times < xmin) | (times > xmax), np.nan, value)


def intensity_at(values: Array, x1: float, dx: float, times: Array) -> Array:
    """Praat's "Get value" of an Intensity (cubic), vectorised; nan outside the frames' span.

    Praat's cubic interpolation through the four nearest frames, linear next to the ends,
    constant beyond them, exact on frame times.
    """
    n = len(values)
    x = (times - x1) / dx + 1
    y = np.concatenate([[values[0]], values, [values[-1]]])  # 1-based with edge copies

    def at(i: NDArray[np.int64]) -> Array:
        return y[np.clip(i, 0, n + 1)]

    left = np.floor(x).astype(np.int64)
    right = left + 1
    depth = np.minimum(np.minimum(2, right - 1), n - left)
    yl, yr = at(left), at(right)
    fil, fir = x - left, right - x
    linear = yl + fil * (yr - yl)
    dyl, dyr = 0.5 * (yr - at(left - 1)), 0.5 * (at(right + 1) - yl)
    cubic = (
        yl * fir
        + yr * fil
        - fil * fir * (0.5 * (dyr - dyl) + (fil - 0.5) * (dyl + dyr - 2 * (yr - yl)))
    )
    nearest = at(np.floor(x + 0.5).astype(np.int64))
    out = np.where(depth >= 2, cubic, np.where(depth == 1, linear, nearest))
    out = np.where(x == left, yl, out)
    out = np.where(x < 1, values[0], np.where(x > n, values[-1], out))
    edge = x1 - 0.5 * dx
    return np.where((times < edge) | (times > edge + n * dx), np.nan, out)


def _derivative(values: Array, step_ms: float) -> Array:
    # The seed's finite difference: f[k] - f[k-1] per millisecond, the first set to 0.
    out = np.diff(values, prepend=0.0) / step_ms
    out[0] = 0.0
    return out


def _average(values: Array, n: int) -> Array:
    end = n * (len(values) // n)
    means: Array = values[:end].reshape(-1, n).mean(axis=1)
    return means


class ProsodyColumns(FeatureExtractor):
    """The prosody group's four columns: energy, its derivative, pitch, its derivative."""

    group = "prosody"

    @property
    def dim(self) -> int:  # noqa: D102
        return 4

    @property
    def names(self) -> list[str]:  # noqa: D102
        return ["energy", "energy_derivative", "pitch", "pitch_derivative"]


@FEATURES.register("prosody")
class ProsodyExtractor(ProsodyColumns):
    """Energy (intensity), its derivative, pitch, its derivative: 4 columns, as the seed.

    Praat's pitch and intensity are read every ``1/(10 fps)`` s, normalised as the seed does
    (``max(log(intensity) - 3, 0)``, ``max(log(pitch + 1) - 4, 0)``, unvoiced pitch 0),
    differentiated per millisecond and averaged over each group of ten.
    """

    def extract(self, clip: Clip) -> NDArray[np.floating]:  # noqa: D102
        import parselmouth

        step = 1 / clip.fps / 10
        sound = parselmouth.Sound(
            clip.audio.astype(np.float64), sampling_frequency=clip.sample_rate
        )
        times = np.arange(0, sound.get_total_duration() - step, step)
        pitch = sound.to_pitch(time_step=step)
        intensity = sound.to_intensity(time_step=step)
        f0 = pitch_at(
            pitch.selected_array["frequency"], pitch.x1, pitch.dx, pitch.xmin, pitch.xmax, times
        )
        level = intensity_at(intensity.values[0], intensity.x1, intensity.dx, times)
        level = np.clip(np.nan_to_num(level), np.finfo(np.float64).eps, None)
        pitch_norm = np.clip(np.log(np.nan_to_num(f0) + 1) - 4, 0, None)
        energy = np.clip(np.log(level) - 3, 0, None)
        step_ms = 1000 * step
        columns = [
            energy,
            _derivative(energy, step_ms),
            pitch_norm,
            _derivative(pitch_norm, step_ms),
        ]
        return np.stack([_average(c, 10) for c in columns], axis=1)
