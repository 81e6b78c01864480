import lightning
import torch

from cospeech.config import load_config, to_container
from cospeech.data.datamodule import GestureDataModule
from cospeech.lit import GestureModule


def quiet_trainer(root, **options):
    """A Trainer without progress bar or model summary, writing under ``root``."""
    return lightning.Trainer(
        enable_progress_bar=False, enable_model_summary=False, default_root_dir=root, **options
    )


def test_fit_validate_predict_and_rebuild_from_checkpoint(cache, tmp_path):
    config = to_container(load_config("tiny"))
    lightning.seed_everything(0, verbose=False)
    dm = GestureDataModule(
        cache, batch_size=4, crop_frames=40, crops_per_epoch=8, eval_batch_size=2
    )
    module = GestureModule(network=config["model"]["network"], lr=1e-3)
    trainer = quiet_trainer(
        tmp_path, max_steps=3, logger=False, limit_val_batches=1, gradient_clip_val=1.0
    )
    before = [p.detach().clone() for p in module.parameters()]
    trainer.fit(module, dm)
    assert any(not torch.equal(a, b) for a, b in zip(before, module.parameters(), strict=True))
    assert trainer.optimizers[0].defaults["fused"]  # one kernel for all the parameters
    metrics = trainer.callback_metrics
    assert torch.isfinite(metrics["val/loss"]) and {"val/pose", "val/root_pose"} <= set(metrics)
    predictions = trainer.predict(module, dm.predict_dataloader())
    assert predictions[0][0].shape == (599, 78)
    checkpoint = next(tmp_path.rglob("*.ckpt"))
    rebuilt = GestureModule.load_from_checkpoint(checkpoint, weights_only=False)
    for a, b in zip(module.parameters(), rebuilt.parameters(), strict=True):
        torch.testing.assert_close(a, b)


class ImageLogger(lightning.pytorch.loggers.Logger):
    """Records what TensorBoard's add_image would get."""

    def __init__(self):
        super().__init__()
        self.images = []

    @property
    def name(self):
        return "images"

    @property
    def version(self):
        return 0

    @property
    def experiment(self):
        return self

    def add_image(self, tag, image, step):
        self.images.append((tag, image, step))

    def log_metrics(self, metrics, step=None):
        pass

    def log_hyperparams(self, params, *args, **kwargs):
        pass


def test_validation_logs_the_alignment_image(cache, tmp_path):
    config = to_container(load_config("tiny"))
    dm = GestureDataModule(
        cache, batch_size=2, crop_frames=30, crops_per_epoch=2, eval_batch_size=2
    )
    logger = ImageLogger()
    trainer = quiet_trainer(
        tmp_path,
        max_steps=1,
        logger=logger,
        enable_checkpointing=False,
        limit_val_batches=1,
        num_sanity_val_steps=0,
    )
    trainer.fit(GestureModule(network=config["model"]["network"]), dm)
    tag, image, _ = logger.images[0]
    assert tag == "val/alignment" and image.shape == (1, 599, 599)
    assert image.min() >= 0 and image.max() == 1


def test_mixed_precision_with_clipping_keeps_adam_unfused(cache, tmp_path):
    # Lightning's clipping unscales the gradients itself, which a fused Adam does not allow.
    config = to_container(load_config("tiny"))
    dm = GestureDataModule(cache, batch_size=2, crop_frames=20, crops_per_epoch=2)
    module = GestureModule(network=config["model"]["network"], lr=1e-3)
    before = [p.detach().clone() for p in module.parameters()]
    trainer = quiet_trainer(
        tmp_path,
        max_steps=1,
        precision="bf16-mixed",
        gradient_clip_val=1.0,
        logger=False,
        enable_checkpointing=False,
        limit_val_batches=0,
    )
    trainer.fit(module, dm)
    assert not trainer.optimizers[0].defaults["fused"]
    assert any(not torch.equal(a, b) for a, b in zip(before, module.parameters(), strict=True))


def test_adam_is_unfused_on_cpu_before_torch_2_4(monkeypatch):
    from torch.torch_version import TorchVersion

    from cospeech.lit.module import adam

    params = [torch.nn.Parameter(torch.zeros(3))]
    assert adam(params, 1e-3, 0.0).defaults["fused"]
    monkeypatch.setattr(torch, "__version__", TorchVersion("2.3.1"))  # no fused CPU Adam there
    assert not adam(params, 1e-3, 0.0).defaults["fused"]
