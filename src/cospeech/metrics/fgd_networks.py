"""The feature networks FGD can be computed with, by name.

An FGD network is an autoencoder of ``(B, window, channels)`` windows of joint positions whose
bottleneck is the feature space. Each knows how it is trained (its reconstruction loss and
optimiser) and what to store to be rebuilt (:meth:`FGDNetwork.config`):

- ``"cospeech"`` (:class:`MotionAutoencoder`): cospeech's small convolutional autoencoder.
- ``"genea2022"`` (:class:`GeneaEmbeddingNet`): the embedding net of GENEA 2022's FGD scripts
  (genea_numerical_evaluations, ``FGD/embedding_net.py`` and ``FGD/train_AE.py``), layer for
  layer, with their loss and optimiser. GENEA published no weights, so FGDs from it compare
  across runs of the same trained file, not with the challenge's printed values.
"""

from __future__ import annotations

from typing import Any, ClassVar

import torch
from torch import nn

__all__ = ["FGD_NETWORKS", "FGDNetwork", "GeneaEmbeddingNet", "MotionAutoencoder"]


class FGDNetwork(nn.Module):
    """Base class of FGD feature networks (subclass it and add it to :data:`FGD_NETWORKS`).

    Args:
        channels: Channels per frame (joints x 3).
        window: Frames per window.
    """

    name: ClassVar[str] = ""

    def __init__(self, channels: int, window: int) -> None:
        super().__init__()
        self.channels = channels
        self.window = window

    def encode(self, x: torch.Tensor) -> torch.Tensor:
        """``x: (B, window, channels)`` -> ``(B, latent)`` features."""
        raise NotImplementedError

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Reconstruction of ``x: (B, window, channels)``, same shape."""
        raise NotImplementedError

    def loss(self, x: torch.Tensor) -> torch.Tensor:
        """The training loss of a batch of normalised windows (default: reconstruction MSE)."""
        return nn.functional.mse_loss(self(x), x)

    def optimizer(self, lr: float) -> torch.optim.Optimizer:
        """The optimiser it is trained with (default: Adam)."""
        return torch.optim.Adam(self.parameters(), lr=lr)

    def config(self) -> dict[str, Any]:
        """Keyword arguments that rebuild the network (saved with its weights)."""
        return {"channels": self.channels, "window": self.window}


def _conv_length(n: int) -> int:
    return (n - 1) // 2 + 1  # kernel 3, stride 2, padding 1


class MotionAutoencoder(FGDNetwork):
    """Convolutional autoencoder of ``(B, window, channels)`` motion windows.

    Two stride-2 convolutions and one more, flattened to a ``latent``-d feature; the decoder
    mirrors it with linear upsampling back to the window length.

    Args:
        channels: Channels per frame (joints x 3).
        window: Frames per window.
        latent: Size of the feature FGD compares.
        hidden: Channels of the convolutions.
    """

    name = "cospeech"

    def __init__(self, channels: int, window: int, latent: int = 32, hidden: int = 128) -> None:
        super().__init__(channels, window)
        self.latent = latent
        self.hidden = hidden
        self.reduced = _conv_length(_conv_length(window))
        act = nn.LeakyReLU(0.2)
        self.encoder = nn.Sequential(
            nn.Conv1d(channels, hidden // 2, 3, stride=2, padding=1),
            act,
            nn.Conv1d(hidden // 2, hidden, 3, stride=2, padding=1),
            act,
            nn.Conv1d(hidden, hidden, 3, padding=1),
            act,
            nn.Flatten(),
            nn.Linear(hidden * self.reduced, latent),
        )
        self.expand = nn.Linear(latent, hidden * self.reduced)
        self.decoder = nn.Sequential(
            nn.Conv1d(hidden, hidden, 3, padding=1),
            act,
            nn.Upsample(size=window, mode="linear", align_corners=False),
            nn.Conv1d(hidden, hidden // 2, 3, padding=1),
            act,
            nn.Conv1d(hidden // 2, channels, 3, padding=1),
        )

    def encode(self, x: torch.Tensor) -> torch.Tensor:  # noqa: D102
        return self.encoder(x.transpose(1, 2))  # type: ignore[no-any-return]

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # noqa: D102
        z = self.expand(self.encode(x)).view(len(x), -1, self.reduced)
        return self.decoder(z).transpose(1, 2)  # type: ignore[no-any-return]

    def config(self) -> dict[str, Any]:  # noqa: D102
        return {**super().config(), "latent": self.latent, "hidden": self.hidden}


def _conv_block(c_in: int, c_out: int, kernel: int, stride: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv1d(c_in, c_out, kernel, stride), nn.BatchNorm1d(c_out), nn.LeakyReLU(0.2)
    )


class GeneaEmbeddingNet(FGDNetwork):
    """GENEA 2022's FGD embedding net (``FGD/embedding_net.py``), layer for layer.

    Encoder: convolutions 3, 3 and 4/stride 2 with BatchNorm and LeakyReLU(0.2), one more to 32
    channels, flattened, then Linear 256 -> 128 -> 32 with BatchNorm. Decoder: Linear 64 ->
    ``4 x window``, two transposed and two plain convolutions. The script's
    ``nn.LeakyReLU(True)`` between its linear layers sets a negative slope of 1.0, the identity:
    kept, so trained networks behave as GENEA's do. GENEA used windows of 30, 60 and 90 frames;
    any window of 12 frames or more builds.

    Args:
        channels: Channels per frame (174 for GENEA 2022's 58 joints).
        window: Frames per window.
    """

    name = "genea2022"

    def __init__(self, channels: int, window: int) -> None:
        super().__init__(channels, window)
        reduced = (window - 8) // 2 + 1 - 2
        if reduced < 1:
            raise ValueError(
                f"GENEA's FGD network needs windows of 12 frames or more, got {window}"
            )
        self.encoder_convs = nn.Sequential(
            _conv_block(channels, 128, 3, 1),
            _conv_block(128, 64, 3, 1),
            _conv_block(64, 64, 4, 2),
            nn.Conv1d(64, 32, 3),
        )
        identity_slope = 1.0  # `nn.LeakyReLU(True)` in the script
        self.encoder_out = nn.Sequential(
            nn.Linear(32 * reduced, 256),
            nn.BatchNorm1d(256),
            nn.LeakyReLU(identity_slope),
            nn.Linear(256, 128),
            nn.BatchNorm1d(128),
            nn.LeakyReLU(identity_slope),
            nn.Linear(128, 32),
        )
        self.decoder_in = nn.Sequential(
            nn.Linear(32, 64),
            nn.BatchNorm1d(64),
            nn.LeakyReLU(identity_slope),
            nn.Linear(64, 4 * window),
        )
        self.decoder = nn.Sequential(
            nn.ConvTranspose1d(4, 32, 3),
            nn.BatchNorm1d(32),
            nn.LeakyReLU(0.2),
            nn.ConvTranspose1d(32, 32, 3),
            nn.BatchNorm1d(32),
            nn.LeakyReLU(0.2),
            nn.Conv1d(32, 32, 3),
            nn.Conv1d(32, channels, 3),
        )

    def encode(self, x: torch.Tensor) -> torch.Tensor:  # noqa: D102
        return self.encoder_out(self.encoder_convs(x.transpose(1, 2)).flatten(1))  # type: ignore[no-any-return]

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # noqa: D102
        z = self.decoder_in(self.encode(x)).view(len(x), 4, -1)
        return self.decoder(z).transpose(1, 2)  # type: ignore[no-any-return]

    def loss(self, x: torch.Tensor) -> torch.Tensor:
        """``train_AE.py``: mean L1 of poses plus of frame differences per window, batch sum."""
        recon = self(x)
        per_window = (recon - x).abs().mean(dim=(1, 2))
        per_window = per_window + (recon.diff(dim=1) - x.diff(dim=1)).abs().mean(dim=(1, 2))
        total: torch.Tensor = per_window.sum()
        return total

    def optimizer(self, lr: float) -> torch.optim.Optimizer:
        """Adam with ``train_AE.py``'s betas (0.5, 0.999) (its learning rate is 5e-4)."""
        return torch.optim.Adam(self.parameters(), lr=lr, betas=(0.5, 0.999))


#: FGD networks by the name ``train-fgd --network`` and the saved files use.
FGD_NETWORKS: dict[str, type[FGDNetwork]] = {
    MotionAutoencoder.name: MotionAutoencoder,
    GeneaEmbeddingNet.name: GeneaEmbeddingNet,
}
