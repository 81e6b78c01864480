"""Motion at any frame rate enters at the model's: never a silent mispairing with the speech.

One clip's motion is a smooth function of time, sampled at 24, 30, 60 and 120 fps (sampled, not
resampled by cospeech, so the check is independent of the code it checks) and paired with the
same speech. Each is preprocessed as a corpus of its own; the cached motion of each must equal
the 30-fps one within the resampling's error, frame for frame against the same features.
"""

import numpy as np
import pytest
import soundfile

from cospeech.data.cache import load_manifest, preprocess, read_cached_clip
from cospeech.data.synthetic import SyntheticSpeaker, synthesize_clip
from cospeech.motion import Motion, genea_skeleton, write_bvh

SECONDS = 4.0
RATES = (24, 30, 60, 120)


def smooth_motion(fps: float, seconds: float = SECONDS) -> Motion:
    """Every rotation channel a sum of slow sines around the rest pose (degrees), root swaying."""
    sk = genea_skeleton()
    t = np.arange(round(seconds * fps)) / fps
    channels = np.broadcast_to(sk.rest_channels(), (len(t), sk.n_channels)).copy()
    rng = np.random.default_rng(7)
    for j in range(sk.n_joints):
        for c in sk.rotation_columns(j):
            freq, phase = rng.uniform(0.2, 1.2, 2), rng.uniform(0, 2 * np.pi, 2)
            amp = rng.uniform(5, 25, 2)
            channels[:, c] += sum(
                a * np.sin(2 * np.pi * f * t + p) for a, f, p in zip(amp, freq, phase, strict=True)
            )
    root = sk.position_columns(0)
    assert root is not None
    channels[:, root[0]] += 5 * np.sin(2 * np.pi * 0.3 * t)
    return Motion(sk, channels, 1.0 / fps)


@pytest.fixture(scope="module")
def caches(tmp_path_factory):
    base = tmp_path_factory.mktemp("rates")
    audio, _, _ = synthesize_clip(SECONDS, SyntheticSpeaker.make(0, 1), seed=3)
    out = {}
    for fps in RATES:
        root = base / f"corpus{fps}"
        root.mkdir()
        soundfile.write(root / "clip.wav", audio, 44100)
        write_bvh(smooth_motion(fps), root / "clip.bvh")
        cache = base / f"cache{fps}"
        preprocess(root, cache, recipe="tiny_realtime", workers=0, progress=False)
        out[fps] = cache
    return out


@pytest.mark.parametrize("fps", [r for r in RATES if r != 30])
def test_cached_motion_equals_the_30_fps_one(caches, fps):
    reference = read_cached_clip(caches[30] / "trn" / "clip.npz")
    other = read_cached_clip(caches[fps] / "trn" / "clip.npz")
    # The same speech, so the same features and the same frame count: aligned frame for frame.
    np.testing.assert_array_equal(other["features"], reference["features"])
    assert other["motion"].shape == reference["motion"].shape
    assert abs(reference["motion"].shape[0] - SECONDS * 30) <= 1  # the features' frame rule
    error = np.abs(other["motion"] - reference["motion"]).max()
    # Interpolation error of slow motion at 24 fps is a few thousandths (expmap, radians); a
    # mispairing (the motion cut to the first half, or played 1.25x fast) is tenths.
    assert error < 0.02, error
    assert load_manifest(caches[fps])["spec"]["fps"] == 30


def test_the_tolerance_tells_a_mispairing(caches):
    """What the 60-fps clip used to be, its first half played at 30 fps, is far outside it."""
    reference = read_cached_clip(caches[30] / "trn" / "clip.npz")["motion"]
    n = len(reference) // 2
    played_slow = reference[np.arange(2 * n) // 2]  # frame k shows time k/60 instead of k/30
    assert np.abs(played_slow - reference[: 2 * n]).max() > 0.2
