"""The tiny recipe learns the synthetic corpus: free-running output beats the mean pose."""

from cospeech.demo import heldout_error
from cospeech.generate import Generator


def test_tiny_recipe_free_running_beats_the_mean_pose(corpus, cache, tiny_checkpoint):
    generator = Generator.from_checkpoint(tiny_checkpoint, prenet_dropout=False)
    model, mean_pose = heldout_error(generator, corpus, cache)
    assert model < 0.8 * mean_pose, (model, mean_pose)
