"""The tiny recipe learns the synthetic corpus: free-running output beats the mean pose."""

from cospeech.demo import heldout_error
from cospeech.generate import Generator
from cospeech.lit.cli import run_lightning_cli


def test_tiny_recipe_free_running_beats_the_mean_pose(corpus, cache, tmp_path):
    # The recipe as `cospeech demo` trains it, for half its steps (seed 0 from the recipe).
    args = ["fit", "--config", "tiny", "--data.cache", str(cache), "--trainer.max_steps", "300"]
    args += ["--trainer.default_root_dir", str(tmp_path), "--trainer.enable_progress_bar", "false"]
    cli = run_lightning_cli(args)
    checkpoint = cli.trainer.checkpoint_callback.last_model_path
    generator = Generator.from_checkpoint(checkpoint, prenet_dropout=False)
    model, mean_pose = heldout_error(generator, corpus, cache)
    assert model < 0.8 * mean_pose, (model, mean_pose)
