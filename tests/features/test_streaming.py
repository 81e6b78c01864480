"""A feature stream fed audio in chunks of any size gives the offline pipeline's frames."""

import dataclasses

import numpy as np
import pytest

from cospeech.data.clip import Clip, audio_frame_count
from cospeech.data.synthetic import SyntheticSpeaker, synthesize_clip
from cospeech.features import FeatureError, FeaturePipeline, FeatureStream, FrameProsodyExtractor
from cospeech.features.base import frame_hop

RATE = 44100
REALTIME = {
    "extractors": [
        {"class_path": "log_mel", "init_args": {"n_mels": 64, "n_fft": 2048}},
        {"class_path": "frame_prosody", "init_args": {"n_fft": 2048}},
        {"class_path": "speaker", "init_args": {"n_speakers": 4}},
    ]
}


@pytest.fixture(scope="module")
def speech() -> Clip:
    """20 s of the synthetic corpus's speech, speaker 2 (a real clip's length)."""
    audio, _, _ = synthesize_clip(20.0, SyntheticSpeaker.make(2, 4), seed=5)
    return Clip(audio, RATE, speaker=2, name="speech")


def streamed(pipeline, clip, sizes, stats=None):
    stream = FeatureStream(pipeline, stats, clip.sample_rate, clip.speaker)
    pieces, i = [], 0
    for n in sizes:
        if i >= len(clip.audio):
            break
        pieces.append(stream.push(clip.audio[i : i + n]))
        assert pieces[-1].shape[1] == pipeline.dim
        assert stream.frames <= clip.n_frames  # never a frame the whole clip's rule drops
        i += n
    pieces.append(stream.finish())
    return np.concatenate(pieces)


def chunk_sizes(kind, n_samples):
    if kind == "random":
        rng = np.random.default_rng(0)
        return rng.integers(1, 20_000, size=n_samples).tolist()
    size = {"10ms": RATE // 100, "100ms": RATE // 10}[kind]
    return [size] * (n_samples // size + 1)


@pytest.mark.parametrize("kind", ["10ms", "100ms", "random"])
def test_stream_equals_offline_pipeline(speech, kind):
    pipeline = FeaturePipeline.from_config(REALTIME)
    offline = pipeline.extract(speech).values
    got = streamed(pipeline, speech, chunk_sizes(kind, len(speech.audio)))
    assert got.shape == offline.shape == (speech.n_frames, 72)
    mel, prosody = pipeline.slices["mel"], pipeline.slices["prosody"]
    # librosa's centred frames vs the stream's uncentred ones: the same samples, to rounding.
    np.testing.assert_allclose(got[:, mel], offline[:, mel], atol=1e-5, rtol=0)
    np.testing.assert_array_equal(got[:, prosody], offline[:, prosody])  # the same code path
    np.testing.assert_array_equal(got[:, pipeline.slices["speaker"]], offline[:, 68:])


def test_one_sample_at_a_time(speech):
    clip = dataclasses.replace(speech, audio=speech.audio[: 4 * RATE])  # 176 400 pushes
    pipeline = FeaturePipeline.from_config(REALTIME)
    offline = pipeline.extract(clip).values
    got = streamed(pipeline, clip, [1] * len(clip.audio))
    np.testing.assert_allclose(got, offline, atol=1e-5, rtol=0)


def test_frames_come_out_as_soon_as_they_are_decided(speech):
    pipeline = FeaturePipeline.from_config(REALTIME)
    stream = FeatureStream(pipeline, None, RATE, 2)
    hop = frame_hop(RATE, 30.0)
    assert stream.ahead == 1024  # half of the 2048-sample windows
    # Frame k waits for its window (k * hop + 1024 samples) and for the clip's frame rule to
    # keep it (the audio past (k + 1) * hop): the rule is the longer wait, one frame.
    assert stream.lookahead_seconds == pytest.approx(1 / 30, abs=1e-4)
    for n in range(1, 6 * hop):
        stream.push(speech.audio[n - 1 : n])
        window = (n - 1024) // hop + 1
        assert stream.frames == max(0, min(window, audio_frame_count(n, RATE))), n
    assert stream.frames == 5


def test_stream_normalises_with_the_statistics(speech):
    pipeline = FeaturePipeline.from_config(REALTIME)
    raw = pipeline.extract(speech).values
    stats = pipeline.fit_stats([raw])
    got = streamed(pipeline, speech, [RATE // 10] * 201, stats)
    np.testing.assert_allclose(got, stats.normalize(raw), atol=1e-4, rtol=0)


def test_short_and_finished_streams():
    pipeline = FeaturePipeline.from_config(REALTIME)
    stream = FeatureStream(pipeline, None, RATE, 0)
    stream.push(np.zeros(100, np.float32))
    with pytest.raises(FeatureError, match="too short for one frame"):
        stream.finish()
    stream = FeatureStream(pipeline, None, RATE, 0)
    decided = len(stream.push(np.zeros(RATE, np.float32)))
    assert decided + len(stream.finish()) == audio_frame_count(RATE, RATE)
    with pytest.raises(FeatureError, match="finished"):
        stream.push(np.zeros(10, np.float32))
    with pytest.raises(FeatureError, match="1-D"):
        FeatureStream(pipeline, None, RATE, 0).push(np.zeros((10, 2), np.float32))


@pytest.mark.parametrize("extractor", ["prosody", "mfcc", "transcript"])
def test_whole_recording_features_are_refused_by_name(extractor):
    spec = {"extractors": [*REALTIME["extractors"][:1], {"class_path": extractor}]}
    pipeline = FeaturePipeline.from_config(spec)
    with pytest.raises(FeatureError, match=r"features.extractors\[1\] .* is not streamable"):
        FeatureStream(pipeline, None, RATE, 0)


def test_frame_prosody_follows_the_voice(speech):
    values = FrameProsodyExtractor()(speech)
    energy, pitch = values[:, 0], values[:, 2]
    voiced = pitch > 0
    assert 0.2 < voiced.mean() < 0.95  # speech with pauses
    assert energy[voiced].mean() > energy[~voiced].mean()
    # The speaker's pitch (95 + 125 * 2 / 3 Hz at phrase starts) in the seed's units.
    f0 = np.exp(pitch[voiced] + 4) - 1
    assert 100 < np.median(f0) < 300
    assert values[0, 1] == values[0, 3] == 0.0  # derivatives start at 0


def test_int16_chunks_are_scaled_as_sound_files_are(speech):
    pipeline = FeaturePipeline.from_config(REALTIME)
    pcm = (np.clip(speech.audio, -1, 32767 / 32768) * 32768).astype(np.int16)
    as_floats = dataclasses.replace(speech, audio=(pcm / 32768.0).astype(np.float32))
    offline = pipeline.extract(as_floats).values
    stream = FeatureStream(pipeline, None, RATE, 2)
    got = np.concatenate([stream.push(c) for c in np.array_split(pcm, 50)] + [stream.finish()])
    np.testing.assert_allclose(got, offline, atol=1e-5, rtol=0)
    with pytest.raises(FeatureError, match="signed integer PCM"):
        FeatureStream(pipeline, None, RATE, 2).push(np.zeros(10, np.uint8))
