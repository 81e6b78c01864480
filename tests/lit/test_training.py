"""The tiny recipe learns the synthetic corpus: validation loss far below the mean pose's."""

import lightning
import numpy as np
import torch

from cospeech.config import load_config, to_container
from cospeech.data.datamodule import GestureDataModule
from cospeech.lit import GestureModule


def test_tiny_model_beats_the_mean_pose(cache):
    config = to_container(load_config("tiny"))
    lightning.seed_everything(0, verbose=False)
    dm = GestureDataModule(
        cache, batch_size=8, crop_frames=60, train_splits=["trn"], val_splits=["val"]
    )
    module = GestureModule(network=config["model"]["network"], lr=3e-3, normalize_motion=True)
    trainer = lightning.Trainer(
        max_steps=80,
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        gradient_clip_val=1.0,
        check_val_every_n_epoch=1000,
    )
    trainer.fit(module, dm)
    train_motion = np.concatenate([c.motion for c in dm.clips["trn"]])
    mean_pose = train_motion.mean(axis=0)
    module.eval()
    errors, baseline = [], []
    with torch.no_grad():
        for clip in dm.clips["val"]:
            features = torch.from_numpy(clip.features)[None]
            target = torch.from_numpy(clip.motion)[None]
            lengths = torch.tensor([len(clip.features)])
            out = module.model(
                features, lengths, module.to_model_space(target)
            )  # as validation does
            predicted = module.from_model_space(out.postnet)[0].numpy()
            errors.append(((predicted - clip.motion)[:, :75] ** 2).mean())
            baseline.append(((clip.motion - mean_pose)[:, :75] ** 2).mean())
    assert np.mean(errors) < 0.5 * np.mean(baseline), (np.mean(errors), np.mean(baseline))
