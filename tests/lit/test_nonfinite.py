"""A non-finite loss stops training with a message naming step and batch, or skips the batch."""

import lightning
import pytest
import torch

from cospeech.data.datamodule import GestureBatch
from cospeech.errors import TrainingError
from cospeech.lit import GestureModule

NETWORK = {
    "in_dim": 5, "out_dim": 4, "encoder_dim": 8, "prenet_dim": 4, "attention_rnn_dim": 8,
    "decoder_rnn_dim": 8, "postnet_channels": 8,
}  # fmt: skip


def batches(poisoned: int, count: int = 4) -> list[GestureBatch]:
    torch.manual_seed(0)
    out = []
    for k in range(count):
        features = torch.randn(2, 12, 5)
        if k == poisoned:
            features[1, 3, 0] = torch.nan
        out.append(
            GestureBatch(
                features, torch.randn(2, 12, 4), torch.tensor([12, 12]), [f"a{k}", f"b{k}"]
            )
        )
    return out


def fit(module, data):
    trainer = lightning.Trainer(
        max_epochs=1,
        logger=False,
        enable_checkpointing=False,
        enable_progress_bar=False,
        enable_model_summary=False,
    )
    trainer.fit(module, torch.utils.data.DataLoader(data, batch_size=None))


def test_a_nonfinite_loss_stops_training_before_touching_the_weights():
    module = GestureModule(network=NETWORK)
    before = [p.detach().clone() for p in module.parameters()]
    with pytest.raises(TrainingError, match=r"step 1, batch 1 \(clips a1, b1\)"):
        fit(module, batches(poisoned=1, count=3))
    after = list(module.parameters())
    assert all(torch.isfinite(p).all() for p in after)
    # the clean first batch was applied, the poisoned one was not
    assert any(not torch.equal(a, b) for a, b in zip(before, after, strict=True))


def test_skip_leaves_the_batch_out():
    module = GestureModule(network=NETWORK, nonfinite="skip")
    before = [p.detach().clone() for p in module.parameters()]
    with pytest.warns(UserWarning, match="batch skipped"):
        fit(module, batches(poisoned=0, count=1))
    for a, b in zip(before, module.parameters(), strict=True):
        assert torch.equal(a, b)  # nothing applied, nothing corrupted
    with pytest.warns(UserWarning, match="batch skipped"):
        fit(module, batches(poisoned=2))
    assert all(torch.isfinite(p).all() for p in module.parameters())


def test_unknown_policy_is_refused():
    with pytest.raises(ValueError, match="nonfinite"):
        GestureModule(network=NETWORK, nonfinite="ignore")
