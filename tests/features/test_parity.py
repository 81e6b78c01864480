"""cospeech's features equal the seed's on the reference clip (fixture recorded from its code)."""

import numpy as np
import pytest

from cospeech.features import (
    LogMelExtractor,
    MFCCExtractor,
    ProsodyExtractor,
    TranscriptExtractor,
    WordVectors,
)
from cospeech.features.pipeline import FeaturePipeline


def test_frame_count_is_the_seeds(arctic_clip, reference):
    # 4.0 s: 121 spectral frames, 119 prosody frames; the seed crops to the shortest.
    assert arctic_clip.duration == 4.0
    assert arctic_clip.n_frames == 119 == len(reference["mfcc"])


@pytest.mark.parametrize(
    ("extractor", "key", "tolerance"),
    [
        (LogMelExtractor(), "melspectrogram", 1e-4),
        (MFCCExtractor(), "mfcc", 1e-4),
        (ProsodyExtractor(), "prosody", 1e-3),
    ],
    ids=["log_mel", "mfcc", "prosody"],
)
def test_speech_features_match_the_seed(arctic_clip, reference, extractor, key, tolerance):
    values = extractor(arctic_clip)
    assert values.dtype == np.float32 and values.shape == reference[key].shape
    np.testing.assert_allclose(values, reference[key], rtol=0, atol=tolerance)


def test_prosody_equals_praats_own_getters(arctic_clip):
    # The vectorised sampling must give what parselmouth's per-time getters give.
    import parselmouth

    from cospeech.features.prosody import intensity_at, pitch_at

    sound = parselmouth.Sound(arctic_clip.audio.astype(np.float64), arctic_clip.sample_rate)
    step = 1 / 300
    times = np.arange(0, sound.get_total_duration() - step, step)
    pitch, intensity = sound.to_pitch(time_step=step), sound.to_intensity(time_step=step)
    expected_f0 = np.array([pitch.get_value_at_time(t) for t in times])
    expected_db = np.array([intensity.get_value(t) for t in times])
    f0 = pitch_at(
        pitch.selected_array["frequency"], pitch.x1, pitch.dx, pitch.xmin, pitch.xmax, times
    )
    db = intensity_at(intensity.values[0], intensity.x1, intensity.dx, times)
    np.testing.assert_array_equal(np.isnan(f0), np.isnan(expected_f0))
    np.testing.assert_allclose(f0[~np.isnan(f0)], expected_f0[~np.isnan(f0)], rtol=1e-12)
    np.testing.assert_array_equal(np.isnan(db), np.isnan(expected_db))
    np.testing.assert_allclose(db[~np.isnan(db)], expected_db[~np.isnan(db)], rtol=1e-12)


def test_transcript_features_match_the_seed(arctic_clip, reference, vectors_file):
    extractor = TranscriptExtractor(WordVectors.load(vectors_file))
    values = extractor(arctic_clip)
    np.testing.assert_array_equal(values, reference["text"])
    # The awkward rows are really there: laughter, silence gaps, an unknown word.
    assert values[:, -2].sum() == 9 and values[:, -1].sum() == 21
    zxq = slice(int(1.5 * 30), int(1.83 * 30))
    assert not values[zxq, :300].any() and not values[zxq, -1].any()


def test_pipeline_is_427_columns_in_the_presets_order(arctic_clip, reference, vectors_file):
    pipeline = FeaturePipeline.from_recipe("genea2022_fsh", word_vectors=vectors_file)
    matrix = pipeline.extract(arctic_clip)
    assert matrix.values.shape == (119, 427) and pipeline.dim == 427
    assert list(matrix.slices) == ["mel", "mfcc", "prosody", "text", "speaker"]
    np.testing.assert_allclose(matrix["mel"], reference["melspectrogram"], atol=1e-4)
    np.testing.assert_array_equal(matrix["text"], reference["text"])
    speaker = matrix["speaker"]
    assert (speaker[:, 4] == 1).all() and speaker.sum() == 119
    assert len(pipeline.names) == 427 and pipeline.names[104:108] == [
        "energy",
        "energy_derivative",
        "pitch",
        "pitch_derivative",
    ]
