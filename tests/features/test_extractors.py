"""Contract of every registered feature extractor, and the pipeline."""

import numpy as np
import pytest

from cospeech.data import Clip, parse_transcript
from cospeech.features import FEATURES, FeatureError, TranscriptExtractor, WordVectors
from cospeech.features.pipeline import FeaturePipeline, FeatureStats
from cospeech.testing import check_extractor


def speech_like(seconds: float, rate: int = 44100, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * rate)) / rate
    voiced = (np.sin(2 * np.pi * 3 * t) > 0).astype(float)
    f0 = 120 + 30 * np.sin(2 * np.pi * 0.5 * t)
    tone = np.sin(2 * np.pi * np.cumsum(f0) / rate) + 0.3 * np.sin(4 * np.pi * np.cumsum(f0) / rate)
    return (0.3 * voiced * tone + 0.01 * rng.normal(size=t.shape)).astype(np.float32)


@pytest.mark.parametrize("name", FEATURES.names())
def test_contract(name):
    check_extractor(FEATURES.get(name))


def test_extractor_refuses_to_pad_silently():
    class Short(FEATURES.base):  # type: ignore[misc, valid-type]
        group = "short"
        dim = 1

        def extract(self, clip):
            return np.zeros((clip.n_frames - 1, 1))

    with pytest.raises(FeatureError, match="gave 60 frames for clip 'c', which needs 61"):
        Short()(Clip(speech_like(2.05), 44100, name="c"))


def test_transcript_rules(tmp_path):
    (tmp_path / "v.vec").write_text("3 2\nthere 1 1\nis 2 2\nfriends 3 3\n")
    extractor = TranscriptExtractor(WordVectors.load(tmp_path / "v.vec"), require_transcript=True)
    words = parse_transcript("0.0\t0.2\t \n0.5\t0.9\tthere is\n1.0\t1.1\tunknown\n")
    out = extractor.features(words, 40)
    # empty token: speech (silence flag off) with zero vector
    assert not out[0:6, -1].any() and not out[0:6, :2].any()
    # two words share int(0.5 * 30)=15 .. int(0.9 * 30)=27 evenly: 15-21 and 21-27
    np.testing.assert_array_equal(out[15:21, :2], 1)
    np.testing.assert_array_equal(out[21:27, :2], 2)
    assert out[6:15, -1].all() and out[27:30, -1].all()
    with pytest.raises(FeatureError, match="has no transcript"):
        extractor(Clip(speech_like(1.0), 44100, name="mute"))


def test_words_past_the_audio_are_clipped_with_a_warning():
    clip = Clip(speech_like(1.0), 44100, words=parse_transcript("0.5\t3.0\tlong\n"), name="short")
    with pytest.warns(UserWarning, match="end after the audio .* clipped"):
        out = TranscriptExtractor()(clip)
    assert out.shape == (clip.n_frames, 302) and not out[15:, -1].any()


def test_speaker_out_of_range_and_missing():
    cls = FEATURES.get("speaker")
    with pytest.raises(FeatureError, match=r"speaker index 17 outside 0\.\.16"):
        cls()(Clip(speech_like(0.5), 44100, speaker=17))
    with pytest.raises(FeatureError, match="has no speaker"):
        cls()(Clip(speech_like(0.5), 44100))


def test_pipeline_zero_and_stats():
    pipeline = FeaturePipeline(
        [
            FEATURES.get("log_mel")(),
            FEATURES.get("prosody")(),
            FEATURES.get("speaker")(n_speakers=3),
        ],
        zero=["prosody"],
    )
    clips = [Clip(speech_like(1.0, seed=s), 44100, speaker=s, name=str(s)) for s in range(3)]
    matrices = [pipeline.extract(c).values for c in clips]
    assert not matrices[0][:, pipeline.slices["prosody"]].any()
    stats = pipeline.fit_stats(matrices)
    normalized = stats.normalize(np.concatenate(matrices))
    mel = normalized[:, pipeline.slices["mel"]]
    np.testing.assert_allclose(mel.mean(axis=0), 0, atol=1e-4)
    np.testing.assert_allclose(mel.std(axis=0), 1, atol=1e-3)
    # one-hot and zeroed groups pass through unchanged
    np.testing.assert_array_equal(
        normalized[:, pipeline.slices["speaker"]],
        np.concatenate(matrices)[:, pipeline.slices["speaker"]],
    )
    assert FeatureStats.from_dict(stats.to_dict()).to_dict() == stats.to_dict()
    with pytest.raises(Exception, match="names groups the pipeline lacks"):
        FeaturePipeline([FEATURES.get("mfcc")()], zero=["prosody"])


def test_recipe_names_unknown_extractor(tmp_path):
    (tmp_path / "r.yaml").write_text("features:\n  extractors:\n    - class_path: nope\n")
    with pytest.raises(Exception, match="unknown feature extractor 'nope'"):
        FeaturePipeline.from_recipe(tmp_path / "r.yaml")


def test_without_a_transcript_silence_comes_from_the_audio_energy():
    rate = 44100
    audio = np.zeros(2 * rate, dtype=np.float32)
    audio[rate // 2 : rate] = 0.5 * np.sin(np.arange(rate // 2) * 2 * np.pi * 200 / rate)
    with pytest.warns(UserWarning, match="no transcript.*audio energy"):
        out = TranscriptExtractor(dim=4)(Clip(audio, rate, name="untranscribed"))
    silence = out[:, -1]
    # frames 15..29 hold the tone (0.5 s .. 1.0 s); the rest is silent
    assert not silence[16:29].any() and silence[:14].all() and silence[31:].all()
    assert not out[:, :-1].any()
