from pathlib import Path

import numpy as np
import pytest
import torch

from cospeech.losses import LOSSES, WeightedSum, preset_loss
from cospeech.models import GestureOutput
from cospeech.testing import check_loss_term

FIXTURE = Path(__file__).parent.parent / "fixtures" / "tacotron2_small_parity.npz"


@pytest.mark.parametrize(("prefix", "root"), [("loss78", 3), ("loss57", 0)])
def test_preset_loss_equals_the_seeds(prefix, root):
    data = np.load(FIXTURE)

    def last(key):
        return torch.from_numpy(data[f"{prefix}_{key}"]).double().transpose(1, 2)

    output = GestureOutput(last("decoder"), last("postnet"), None)
    target = last("targets")
    lengths = torch.full((target.shape[0],), target.shape[1])
    total, parts = preset_loss(root_channels=root)(output, target, lengths)
    assert abs(total.item() - float(data[f"{prefix}_value"])) < 1e-6
    assert set(parts) == (
        {"pose", "velocity", "root_pose", "root_velocity"} if root else {"pose", "velocity"}
    )


@pytest.mark.parametrize("name", LOSSES.names())
def test_contract(name):
    check_loss_term(LOSSES.get(name))


def test_pose_mse_of_an_unpadded_batch_is_torchs():
    target, prediction = torch.randn(3, 20, 6), torch.randn(3, 20, 6)
    term = LOSSES.get("pose_mse")()
    torch.testing.assert_close(
        term(prediction, target, torch.full((3,), 20)),
        torch.nn.functional.mse_loss(prediction, target),
    )


def test_weighted_sum_from_specs_and_outputs():
    loss = WeightedSum(
        [
            {"class_path": "pose_mse", "init_args": {"outputs": ["postnet"], "weight": 0.5}},
            {"class_path": "velocity", "init_args": {"channels": [0, 2]}},
        ]
    )
    target = torch.zeros(2, 10, 4)
    output = GestureOutput(torch.ones(2, 10, 4), 2 * torch.ones(2, 10, 4), None)
    total, parts = loss(output, target, torch.tensor([10, 10]))
    assert parts["pose_mse_0"].item() == pytest.approx(0.5 * 4.0)  # postnet only
    assert parts["velocity_1"].item() == 0.0  # constant outputs have no velocity
    assert total.item() == pytest.approx(2.0)
    with pytest.raises(ValueError, match="outputs must be some of"):
        LOSSES.get("pose_mse")(outputs=["gate"])
