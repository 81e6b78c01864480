"""The tiny recipes learn the synthetic corpus: generated motion beats the mean pose."""

import numpy as np

from cospeech.demo import heldout_error
from cospeech.generate import GenerationInput, Generator, dataset_inputs


def test_tiny_recipe_free_running_beats_the_mean_pose(corpus, cache, tiny_checkpoint):
    generator = Generator.from_checkpoint(tiny_checkpoint, prenet_dropout=False)
    model, mean_pose = heldout_error(generator, corpus, cache)
    assert model < 0.8 * mean_pose, (model, mean_pose)


def test_tiny_flow_follows_its_own_speech_and_beats_the_mean_pose(
    corpus, cache, tiny_flow_checkpoint
):
    items = dataset_inputs(corpus, "val")[0]
    # Each clip's speech swapped for the next clip's, its natural motion kept as the reference.
    swapped = [
        GenerationInput(b.wav, b.tsv, b.speaker, a.label)
        for a, b in zip(items, items[1:] + items[:1], strict=True)
    ]
    own, other, mean_pose = [], [], []
    for seed in range(4):  # samples of a generative model: the mean of 4
        generator = Generator.from_checkpoint(tiny_flow_checkpoint, seed=seed, smoothing=None)
        mse, baseline = heldout_error(generator, corpus, cache)
        own.append(mse)
        mean_pose.append(baseline)
        other.append(heldout_error(generator, corpus, cache, inputs=swapped)[0])
    assert np.mean(own) < 0.8 * np.mean(mean_pose), (own, mean_pose)
    assert np.mean(own) < 0.8 * np.mean(other), (own, other)
    # Guidance 0 (no speech) and 1 give other motion.
    a, b = (
        Generator.from_checkpoint(tiny_flow_checkpoint, seed=0, options={"guidance": g})
        .generate_many(items[:1])[0]
        .channels
        for g in (0.0, 1.0)
    )
    assert np.abs(a - b).max() > 1e-2


def test_tiny_realtime_beats_the_mean_pose_and_streams_what_it_generates(
    corpus, realtime_cache, tiny_realtime_checkpoint
):
    generator = Generator.from_checkpoint(tiny_realtime_checkpoint)
    model, mean_pose = heldout_error(generator, corpus, realtime_cache)
    assert model < 0.8 * mean_pose, (model, mean_pose)
    items = dataset_inputs(corpus, "val")[0]
    swapped = [
        GenerationInput(b.wav, b.tsv, b.speaker, a.label)
        for a, b in zip(items, items[1:] + items[:1], strict=True)
    ]
    other = heldout_error(generator, corpus, realtime_cache, inputs=swapped)[0]
    assert model < 0.8 * other, (model, other)  # its own speech drives it
    # Streamed in 100-ms chunks, a held-out clip gets the frames generated for the whole clip.
    clip = generator.clip(items[0])
    whole = generator.generate(clip)
    chunks = [clip.audio[i : i + 4410] for i in range(0, len(clip.audio), 4410)]
    pieces = list(generator.stream(chunks, speaker=clip.speaker))
    streamed = np.concatenate([p.channels for p in pieces])
    assert streamed.shape == whole.channels.shape
    np.testing.assert_allclose(streamed, whole.channels, atol=1e-3, rtol=0)  # degrees
