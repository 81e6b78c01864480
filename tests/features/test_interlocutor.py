"""Interlocutor features: the inner extractor on the other party's clip, its motion encoded."""

import numpy as np
import pytest

from cospeech.errors import ConfigError
from cospeech.features import FeatureError, InterlocutorFeatures, InterlocutorMotion
from cospeech.features.pipeline import FeaturePipeline
from cospeech.motion import REPRESENTATIONS
from cospeech.testing.examples import sample_clip as dyadic_clip

JOINTS = ["b_head", "b_neck0", "b_r_forearm", "b_l_forearm"]


def test_an_interlocutor_extractor_is_the_inner_one_on_the_other_clip():
    clip = dyadic_clip(2.0)
    wrapped = InterlocutorFeatures({"class_path": "log_mel", "init_args": {"n_mels": 16}})
    assert (wrapped.group, wrapped.dim, wrapped.normalize) == ("interlocutor_mel", 16, True)
    assert wrapped.names[0] == "interlocutor_mel_0"
    own = wrapped.inner(clip)
    np.testing.assert_array_equal(wrapped(clip), wrapped.inner(clip.interlocutor)[: clip.n_frames])
    assert not np.allclose(wrapped(clip), own)  # the other party's speech, not the agent's
    assert not InterlocutorFeatures("speaker").normalize  # one-hot stays one-hot


def test_interlocutor_motion_is_its_representation_encoding():
    clip = dyadic_clip(2.0)
    spec = {"class_path": "expmap", "init_args": {"joints": JOINTS, "root": "body_world"}}
    extractor = InterlocutorMotion(spec)
    assert extractor.dim == 3 * len(JOINTS) + 3
    expected = REPRESENTATIONS.get("expmap")(JOINTS, "body_world").fit(clip.interlocutor.motion)
    np.testing.assert_allclose(
        extractor(clip), expected.encode(clip.interlocutor.motion)[: clip.n_frames], atol=1e-6
    )


def test_missing_interlocutor_parts_are_named():
    clip = dyadic_clip(2.0)
    alone = type(clip)(clip.audio, clip.sample_rate, clip.words, 3, name="solo")
    with pytest.raises(
        FeatureError, match="clip 'solo' has no interlocutor, which interlocutor_mel"
    ):
        InterlocutorFeatures("log_mel")(alone)
    clip.interlocutor.motion = None
    motion = InterlocutorMotion({"class_path": "expmap", "init_args": {"joints": JOINTS}})
    with pytest.raises(FeatureError, match="the interlocutor has no motion"):
        motion(clip)
    with pytest.raises(ConfigError, match="list its joints"):
        InterlocutorMotion("expmap")
    with pytest.raises(ConfigError, match="cannot be another interlocutor"):
        InterlocutorFeatures(InterlocutorFeatures("log_mel"))


def test_the_dyadic_recipes_have_the_baselines_input_sizes():
    assert FeaturePipeline.from_recipe("genea2023_monadic").dim == 427
    dyadic = FeaturePipeline.from_recipe("genea2023_dyadic")
    assert dyadic.dim == 932 == 427 + 427 + 78
    assert dyadic.slices["interlocutor_motion"] == slice(854, 932)
