"""Each metric against its closed form or its defining limit cases."""

import math

import numpy as np
import pytest

from cospeech.metrics import (
    average_acceleration,
    average_jerk,
    average_pairwise_distance,
    beat_consistency,
    frechet_distance,
    frechet_gesture_distance,
    hellinger_distance,
    joint_mae,
    l1_diversity,
    mean_std,
    motion_beats,
    speed_histograms,
)
from cospeech.metrics.beats import audio_onsets

FPS = 30.0


def circle(radius: float, omega: float, frames: int, joints: int = 2) -> np.ndarray:
    """(F, J, 3) every joint on a circle in the xy plane: each derivative has constant norm."""
    t = np.arange(frames) / FPS
    p = np.stack([radius * np.cos(omega * t), radius * np.sin(omega * t), np.zeros_like(t)], -1)
    return np.repeat(p[:, None], joints, axis=1)


@pytest.mark.parametrize(("order", "fn"), [(2, average_acceleration), (3, average_jerk)])
def test_jerk_and_acceleration_of_circular_motion_match_the_closed_form(order, fn):
    radius, omega = 10.0, 2 * np.pi * 1.3
    p = circle(radius, omega, 600)
    # The n-th forward difference of r e^{i w t} has modulus r (2 sin(w h / 2))^n, exactly.
    h = 1 / FPS
    exact = radius * (2 * np.sin(omega * h / 2)) ** order * FPS**order
    assert fn(p, FPS) == pytest.approx(exact, rel=1e-9)
    # ... and tends to the continuous derivative's norm r w^n.
    assert fn(p, FPS) == pytest.approx(radius * omega**order, rel=0.02)


def test_jerk_of_a_sinusoid_averages_abs_cos():
    # x = A sin(w t): |x'''| = A w^3 |cos|, whose mean over whole periods is 2/pi.
    a, omega = 5.0, 2 * np.pi * 0.5
    t = np.arange(int(20 * FPS) + 3) / FPS
    p = np.zeros((len(t), 1, 3))
    p[:, 0, 0] = a * np.sin(omega * t)
    assert average_jerk(p, FPS) == pytest.approx(a * omega**3 * 2 / np.pi, rel=0.01)


def test_set_statistics_use_the_population_std():
    assert mean_std([1.0, 3.0]) == (2.0, 1.0)


def test_hellinger_of_identical_histograms_is_zero_and_of_disjoint_ones_is_one():
    p = np.array([0.2, 0.3, 0.5, 0.0])
    assert hellinger_distance(p, p) == 0.0
    assert hellinger_distance(np.array([0.5, 0.5, 0, 0]), np.array([0, 0, 0.3, 0.7])) == 1.0
    mid = float(hellinger_distance(np.array([1.0, 0.0]), np.array([0.5, 0.5])))
    assert mid == pytest.approx(math.sqrt(1 - math.sqrt(0.5)))


def test_speed_histograms_bin_the_speed_of_each_joint():
    # Constant speed r w per joint: all mass in the one bin that holds it.
    p = circle(10.0, 2.0, 300)  # 20 cm/s
    hist, edges = speed_histograms([p], FPS, bin_width=2.5, max_speed=100)
    assert hist.shape == (2, 40) and np.allclose(hist.sum(1), 1)
    assert np.argmax(hist[0]) == np.searchsorted(edges, 10.0 * 2.0 * 0.9999) - 1
    fast = circle(100.0, 5.0, 300)  # 500 cm/s: beyond the last edge, still counted
    assert speed_histograms([fast], FPS, 2.5, 100)[0][0, -1] == 1.0


def test_fgd_is_zero_for_identical_sets_and_grows_with_a_mean_shift_as_the_formula_says():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(4000, 8)) @ rng.normal(size=(8, 8))
    assert frechet_gesture_distance(a, a) == pytest.approx(0.0, abs=1e-8)
    for shift in (0.5, 1.0, 2.0):
        b = a + shift
        # Same covariance, so FGD = ||mu_a - mu_b||^2 = 8 shift^2.
        assert frechet_gesture_distance(a, b) == pytest.approx(8 * shift**2, rel=1e-6)


def test_frechet_distance_of_known_gaussians():
    # Diagonal covariances: Tr term is sum (sqrt(s1) - sqrt(s2))^2.
    s1, s2 = np.diag([1.0, 4.0, 9.0]), np.diag([4.0, 4.0, 1.0])
    mu1, mu2 = np.zeros(3), np.array([1.0, 0.0, 2.0])
    expected = 5.0 + (1 - 2) ** 2 + 0 + (3 - 1) ** 2
    assert frechet_distance(mu1, s1, mu2, s2) == pytest.approx(expected)
    # A singular covariance (rank 1) is fine: no complex parts, no nan.
    v = np.array([[1.0, 2.0, 3.0]])
    assert frechet_distance(mu1, v.T @ v, mu1, v.T @ v) == pytest.approx(0.0, abs=1e-9)


def test_beat_consistency_is_one_on_the_onsets_and_falls_when_shifted():
    onsets = np.array([1.0, 2.0, 3.5])
    assert beat_consistency(onsets, onsets) == 1.0
    assert beat_consistency(onsets, onsets + 0.3) == pytest.approx(math.exp(-0.5))
    assert beat_consistency(onsets, np.array([])) == 0.0
    assert math.isnan(beat_consistency(np.array([]), onsets))


def test_beat_consistency_from_audio_clicks_and_motion_that_pauses_on_them():
    sr, seconds = 16000, 12.0
    beats = np.arange(1.0, 11.0, 0.8)
    rng = np.random.default_rng(0)
    audio = (rng.normal(size=int(sr * seconds)) * 1e-3).astype(np.float32)
    n = int(0.1 * sr)  # a click: sharp attack, 20 ms decay
    burst = (rng.normal(size=n) * np.exp(-np.arange(n) / (0.02 * sr))).astype(np.float32)
    for b in beats:
        audio[int(b * sr) : int(b * sr) + n] += burst
    onsets = audio_onsets(audio, sr)
    # librosa may mark a click in two neighbouring frames; every onset is at a click, though.
    assert np.abs(onsets[:, None] - beats[None]).min(1).max() < 0.07
    assert np.abs(beats[:, None] - onsets[None]).min(1).max() < 0.07

    def stopping_at(times: np.ndarray) -> np.ndarray:
        # Speed 1 - cos with period 0.8 s, zero at `times`: the hand stops on each beat.
        t = np.arange(int(seconds * FPS)) / FPS
        speed = 1 - np.cos(2 * np.pi * (t - times[0]) / 0.8)
        x = np.cumsum(speed) / FPS * 30
        p = np.zeros((len(t), 1, 3))
        p[:, 0, 0] = x
        return p

    on = beat_consistency(onsets, motion_beats(stopping_at(beats), FPS))
    off = beat_consistency(onsets, motion_beats(stopping_at(beats + 0.4), FPS))
    assert on > 0.9
    assert off < 0.7 * on


def test_diversity_of_identical_windows_is_zero_and_scales_with_spread():
    still = np.zeros((300, 3, 3))
    assert l1_diversity([still]) == 0.0 and average_pairwise_distance([still]) == 0.0
    # Two windows differing by d in every coordinate: L1 diversity d, APD d sqrt(dims).
    two = np.concatenate([np.zeros((30, 3, 3)), np.full((30, 3, 3), 2.0)])
    assert l1_diversity([two]) == pytest.approx(2.0)
    assert average_pairwise_distance([two]) == pytest.approx(2.0 * math.sqrt(30 * 9))


def test_joint_mae_per_joint_cuts_to_the_shorter_sequence():
    g = np.zeros((101, 2, 3))
    n = np.zeros((100, 2, 3))
    n[:, 1] = [1.0, -2.0, 3.0]
    assert joint_mae(g, n).tolist() == [0.0, 2.0]
