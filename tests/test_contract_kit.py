"""cospeech.testing fails a part that breaks its kind's contract, naming the rule.

Every registered part passes it (the contract tests of each kind run it); here a broken
variant of each kind, one rule broken each, must not.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import torch
from torch import Tensor, nn

from cospeech.features import FEATURES
from cospeech.features.speaker import SpeakerExtractor
from cospeech.losses import LOSSES, PoseMSELoss, WeightedSum
from cospeech.models import NETWORKS, GestureNetwork, GestureOutput
from cospeech.models.tacotron2.attention import ATTENTIONS, ContentAttention
from cospeech.motion import REPRESENTATIONS
from cospeech.motion.representations.rotation import EulerRepresentation
from cospeech.testing import ContractError, check_part


class CountsPadding(PoseMSELoss):
    def compute(self, prediction: Tensor, target: Tensor, valid: Tensor) -> Tensor:
        return ((prediction - target) ** 2).mean()


class AttendsToPadding(ContentAttention):
    def allowed(self, lengths: Tensor, step: int, max_len: int) -> Tensor:
        return torch.ones(len(lengths), max_len, dtype=torch.bool, device=lengths.device)


class DriftingDecode(EulerRepresentation):
    def to_euler(self, values: np.ndarray, order: str) -> np.ndarray:
        return np.degrees(values) + 1.0


class NoisySpeaker(SpeakerExtractor):
    def extract(self, clip: Any) -> np.ndarray:
        return super().extract(clip) + np.random.default_rng().normal(size=(clip.n_frames, 1))


class Linear(GestureNetwork):
    def __init__(self, in_dim: int = 7, out_dim: int = 5) -> None:
        super().__init__()
        self.in_dim, self.out_dim = in_dim, out_dim
        self.layer = nn.Linear(in_dim, out_dim)

    def forward(self, inputs, lengths, targets, teacher_forcing=1.0, generator=None):
        out = self.layer(inputs) * (
            torch.arange(inputs.shape[1])[None, :, None] < lengths[:, None, None]
        )
        return GestureOutput(out, out, None)

    def generate(self, inputs, lengths=None, *, seed=None, keep_alignments=True, cache=None):
        lengths = torch.full((len(inputs),), inputs.shape[1]) if lengths is None else lengths
        return self.forward(inputs, lengths, None)

    def default_loss(self, root_channels: int) -> WeightedSum:
        return WeightedSum({"pose_mse": PoseMSELoss()})


class Unseeded(Linear):
    def generate(self, inputs, lengths=None, *, seed=None, keep_alignments=True, cache=None):
        out = super().generate(inputs, lengths).postnet
        out = out + torch.randn_like(out) * (out != 0)
        return GestureOutput(out, out, None)


class PadsGeneration(Linear):
    def generate(self, inputs, lengths=None, *, seed=None, keep_alignments=True, cache=None):
        out = self.layer(inputs)
        return GestureOutput(out, out, None)


class LeaksPadding(Linear):
    """Each frame sees the batch's last frame: padding reaches a shorter clip's valid frames."""

    def generate(self, inputs, lengths=None, *, seed=None, keep_alignments=True, cache=None):
        return super().generate(inputs + inputs[:, -1:], lengths)


@pytest.fixture
def registered():
    """Registers test classes under an alias, and only for the test."""
    added = []

    def register(registry, cls):
        alias = f"contract_kit_{cls.__name__.lower()}"
        registry.register(alias)(cls)
        added.append((registry, alias))

    yield register
    for registry, alias in added:
        del registry._classes[alias]


def test_a_well_kept_family_of_ones_own_passes(registered):
    with pytest.raises(ContractError, match=r"Linear is not registered: register it \(@NETWORKS"):
        check_part(Linear)
    registered(NETWORKS, Linear)
    check_part(Linear)


@pytest.mark.parametrize(
    ("part", "rule"),
    [
        (CountsPadding, "values on padded frames change the loss"),
        (AttendsToPadding, "weight on padded frames"),
        (DriftingDecode, "decoded motion does not encode to the values it came from"),
        (NoisySpeaker, "not deterministic"),
        (Unseeded, "another motion for the same seed"),
        (PadsGeneration, "generated motion past a clip's length"),
        (LeaksPadding, "a clip of a padded batch generates other motion than alone"),
    ],
    ids=lambda v: v.__name__ if isinstance(v, type) else "",
)
def test_a_broken_part_is_refused_by_its_rule(part, rule, registered):
    for registry in (ATTENTIONS, FEATURES, LOSSES, NETWORKS, REPRESENTATIONS):
        if issubclass(part, registry.base):
            registered(registry, part)
    with pytest.raises(ContractError, match=rule):
        check_part(part)


def test_what_is_no_part_is_said():
    with pytest.raises(TypeError, match="not a part the kit checks"):
        check_part(dict)
