import numpy as np
import pytest
from scipy.signal import savgol_filter

from cospeech.errors import MotionError
from cospeech.motion import JointLimits, savgol_smooth


def test_savgol_is_the_presets_filter_and_keeps_cubics():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(120, 5))
    np.testing.assert_allclose(savgol_smooth(x), savgol_filter(x, 9, 3, axis=0))
    t = np.linspace(-1, 1, 50)[:, None]
    cubic = 2 * t**3 - t + 0.5
    np.testing.assert_allclose(savgol_smooth(cubic), cubic, atol=1e-12)
    noisy = np.sin(6 * t) + rng.normal(scale=0.1, size=t.shape)
    assert (
        np.abs(np.diff(savgol_smooth(noisy), 2, axis=0)).mean()
        < np.abs(np.diff(noisy, 2, axis=0)).mean() / 3
    )


def test_short_sequences_shrink_the_window():
    x = np.arange(7.0)[:, None] ** 2
    np.testing.assert_allclose(savgol_smooth(x), savgol_filter(x, 7, 3, axis=0))
    np.testing.assert_array_equal(savgol_smooth(x[:3]), x[:3])
    with pytest.raises(MotionError, match="odd window"):
        savgol_smooth(x, window=8)


def test_joint_limits_fit_percentiles_and_clip():
    rng = np.random.default_rng(1)
    train = rng.uniform(-1, 1, (10000, 3)) * [1, 2, 3]
    limits = JointLimits.fit(train, percentile=1.0)
    np.testing.assert_allclose(limits.lower, [-0.98, -1.96, -2.94], atol=0.03)
    np.testing.assert_allclose(limits.upper, [0.98, 1.96, 2.94], atol=0.03)
    out = limits(np.array([[5.0, -5.0, 0.1]]))
    np.testing.assert_allclose(out, [[limits.upper[0], limits.lower[1], 0.1]])
    wide = JointLimits.fit([train[:10], train[10:]], percentile=0, margin=0.5)
    np.testing.assert_allclose(wide.upper - wide.lower, 2 * (train.max(0) - train.min(0)))
    assert JointLimits.from_dict(limits.to_dict()).to_dict() == limits.to_dict()
    with pytest.raises(MotionError, match="expected 3 columns"):
        limits(np.zeros((2, 4)))


@pytest.mark.parametrize("frames", [3, 8, 9, 10, 57])
@pytest.mark.parametrize("chunks", ["1", "4", "all", "mixed"])
def test_savgol_stream_smooths_as_the_whole_sequence(frames, chunks):
    from cospeech.motion.postprocess import SavgolStream

    x = np.random.default_rng(frames).normal(size=(frames, 4))
    sizes = {"1": [1] * frames, "4": [4] * 15, "all": [frames], "mixed": [2, 7, 1, 30, 30]}
    stream, pieces, i = SavgolStream(9, 3), [], 0
    for n in sizes[chunks]:
        if i >= frames:
            break
        pieces.append(stream.push(x[i : i + n]))
        # Frame t waits for t + 4 (and the first window for nine frames).
        i = min(i + n, frames)
        assert sum(len(p) for p in pieces) == (i - 4 if i >= 9 else 0)
    pieces.append(stream.finish())
    got = np.concatenate([p.reshape(-1, 4) for p in pieces])
    np.testing.assert_allclose(got, savgol_smooth(x, 9, 3), atol=1e-12, rtol=0)
