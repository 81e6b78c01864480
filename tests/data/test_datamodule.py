import lightning
import numpy as np
import torch

from cospeech.data.datamodule import GestureDataModule


def test_batches(cache):
    dm = GestureDataModule(cache, batch_size=4, crop_frames=120, eval_batch_size=3)
    dm.setup("fit")
    assert (dm.feature_dim, dm.motion_dim) == (427, 78)
    lightning.seed_everything(3, verbose=False)
    batch = next(iter(dm.train_dataloader()))
    assert batch.features.shape == (4, 120, 427) and batch.motion.shape == (4, 120, 78)
    assert batch.lengths.tolist() == [120] * 4
    # training frames are normalised with the training-set statistics
    frames = np.concatenate([c.features for c in dm.clips["trn"]])
    mel = frames[:, :64]
    np.testing.assert_allclose(mel.mean(axis=0), 0, atol=1e-3)
    val = next(iter(dm.val_dataloader()))
    assert val.features.shape == (2, 599, 427) and val.lengths.tolist() == [599, 599]
    test = next(iter(dm.predict_dataloader()))
    assert test.motion is None and test.names == ["tst_synthetic_000"]
    # an epoch covers the training frames about once (8 clips x 599 / 120 = 39 crops), in
    # whole batches of 4
    loader = dm.train_dataloader()
    assert len(loader) == 10 and len(loader.sampler) == 40
    # the dataset is every crop position: 8 clips x (599 - 120 + 1) starts
    assert len(loader.dataset) == 8 * 480
    name, features, motion = loader.dataset[480 + 5]
    clip = next(c for c in dm._split_clips(dm.train_splits) if c.name == name)
    np.testing.assert_array_equal(features, clip.features[5:125])
    np.testing.assert_array_equal(motion, clip.motion[5:125])


def test_same_seed_same_crops(cache):
    dm = GestureDataModule(cache, batch_size=2, crop_frames=50)
    dm.setup()
    lightning.seed_everything(7, verbose=False)
    a = next(iter(dm.train_dataloader()))
    lightning.seed_everything(7, verbose=False)
    b = next(iter(dm.train_dataloader()))
    assert torch.equal(a.features, b.features) and a.names == b.names


def test_padding_of_unequal_lengths(cache):
    from cospeech.data.datamodule import collate_clips

    items = [
        ("a", np.ones((5, 3), np.float32), np.ones((5, 2), np.float32)),
        ("b", np.ones((3, 3), np.float32), np.ones((3, 2), np.float32)),
    ]
    batch = collate_clips(items)
    assert batch.features.shape == (2, 5, 3) and batch.lengths.tolist() == [5, 3]
    assert batch.features[1, 3:].abs().sum() == 0 and batch.motion[1, 3:].abs().sum() == 0
