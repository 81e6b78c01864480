"""Fréchet Gesture Distance (Yoon et al., 2020) and its motion autoencoder.

A convolutional autoencoder learns to reconstruct windows of natural joint positions; its
bottleneck is the feature space. FGD is the Fréchet distance between Gaussians fitted to the
features of generated and of natural windows. The autoencoder (cospeech's, or GENEA 2022's: see
:mod:`cospeech.metrics.fgd_networks`) is trainable on any dataset's natural motion
(:func:`train_fgd_model`), and its file carries the network, the window, the joints, the
normalisation, the positions protocol and what it was trained on, so one file defines the metric.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from os import PathLike
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from cospeech.atomic import atomic_path
from cospeech.checkpoint import load_torch_file
from cospeech.errors import CheckpointError, InputFileError
from cospeech.metrics.fgd_networks import FGD_NETWORKS, FGDNetwork, MotionAutoencoder

__all__ = [
    "FGDModel",
    "MotionAutoencoder",
    "file_digest",
    "frechet_distance",
    "frechet_gesture_distance",
    "motion_windows",
    "train_fgd_model",
]

_FORMAT = "cospeech-fgd-2"
_FORMATS = ("cospeech-fgd-1", _FORMAT)  # version 1: cospeech's network, no provenance


def frechet_distance(
    mu1: NDArray[np.floating],
    sigma1: NDArray[np.floating],
    mu2: NDArray[np.floating],
    sigma2: NDArray[np.floating],
) -> float:
    """``||mu1 - mu2||^2 + Tr(S1 + S2 - 2 (S1 S2)^(1/2))`` of two Gaussians.

    ``Tr((S1 S2)^(1/2))`` is computed as ``Tr((A S2 A)^(1/2))`` with ``A = S1^(1/2)``: ``A S2 A`` is
    symmetric positive semi-definite and similar to ``S1 S2``, so two symmetric eigen-decompositions
    give it in float64, with no complex parts or iterative ``sqrtm`` to regularise (what the usual
    scipy.linalg.sqrtm route needs for near-singular covariances).
    """
    mu1, mu2 = np.asarray(mu1, np.float64), np.asarray(mu2, np.float64)
    s1, s2 = np.asarray(sigma1, np.float64), np.asarray(sigma2, np.float64)
    w1, v1 = np.linalg.eigh((s1 + s1.T) / 2)
    root1 = (v1 * np.sqrt(np.clip(w1, 0.0, None))) @ v1.T
    middle = root1 @ ((s2 + s2.T) / 2) @ root1
    trace_root = np.sqrt(np.clip(np.linalg.eigvalsh((middle + middle.T) / 2), 0.0, None)).sum()
    diff = mu1 - mu2
    return float(max(diff @ diff + np.trace(s1) + np.trace(s2) - 2.0 * trace_root, 0.0))


def frechet_gesture_distance(
    features_a: NDArray[np.floating], features_b: NDArray[np.floating]
) -> float:
    """Fréchet distance of two sets of feature vectors, ``(N_a, D)`` and ``(N_b, D)``."""
    a, b = np.asarray(features_a, np.float64), np.asarray(features_b, np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1]:
        raise ValueError(f"features must be (N, D) with the same D, got {a.shape} and {b.shape}")
    if len(a) < 2 or len(b) < 2:
        raise ValueError("FGD needs at least two windows on each side")
    return frechet_distance(a.mean(0), np.cov(a, rowvar=False), b.mean(0), np.cov(b, rowvar=False))


def motion_windows(
    sequences: Sequence[NDArray[np.floating]], window: int, stride: int
) -> NDArray[np.float32]:
    """``(N, window, J * 3)`` windows cut from each ``(F, J, 3)`` sequence every ``stride`` frames.

    Sequences shorter than ``window`` give none.
    """
    out, dims = [], 0
    for s in sequences:
        flat = np.asarray(s, np.float32).reshape(len(s), -1)
        dims = flat.shape[1]
        for start in range(0, len(flat) - window + 1, stride):
            out.append(flat[start : start + window])
    return np.stack(out) if out else np.zeros((0, window, dims), np.float32)


@dataclass
class FGDModel:
    """A trained FGD feature extractor: the network, its normalisation and windowing.

    Args:
        network: The autoencoder.
        mean: ``(channels,)`` per-channel mean of the training windows.
        std: ``(channels,)`` their standard deviation.
        joints: Joint names the positions must have, in order.
        fps: Frame rate of the training data.
        stride: Frames between the starts of consecutive windows.
        protocol: The positions protocol of the training data (``"default"``, ``"genea2022"``);
            the motion it scores must come from the same.
        trained_on: What it was trained on (folder, clips, frames, steps, seed...), for reports.
    """

    network: FGDNetwork
    mean: NDArray[np.float32]
    std: NDArray[np.float32]
    joints: tuple[str, ...]
    fps: float
    stride: int
    protocol: str = "default"
    trained_on: dict[str, Any] = field(default_factory=dict)

    @property
    def window(self) -> int:
        """Frames per window."""
        return self.network.window

    def features(self, sequences: Sequence[NDArray[np.floating]]) -> NDArray[np.float64]:
        """``(N, latent)`` features of every window of ``sequences`` (each ``(F, J, 3)``)."""
        w = motion_windows(sequences, self.window, self.stride)
        if w.shape[-1] != len(self.mean):
            raise ValueError(
                f"positions have {w.shape[-1] // 3} joints; this FGD model was trained on "
                f"{len(self.mean) // 3}"
            )
        x = torch.from_numpy((w - self.mean) / self.std)
        self.network.eval()
        with torch.no_grad():
            feats = [self.network.encode(chunk) for chunk in torch.split(x, 512)] if len(x) else []
        if not feats:
            return np.zeros((0, 1))
        return torch.cat(feats).double().numpy()

    def distance(
        self,
        generated: Sequence[NDArray[np.floating]],
        natural: Sequence[NDArray[np.floating]],
    ) -> float:
        """FGD between two sets of ``(F, J, 3)`` sequences."""
        return frechet_gesture_distance(self.features(generated), self.features(natural))

    def save(self, path: str | PathLike[str]) -> None:
        """Writes the model atomically, as tensors and plain values (``weights_only``-loadable)."""
        payload = {
            "format": _FORMAT,
            "network": self.network.name,
            "config": self.network.config(),
            "state_dict": self.network.state_dict(),
            "mean": torch.from_numpy(self.mean),
            "std": torch.from_numpy(self.std),
            "joints": list(self.joints),
            "fps": self.fps,
            "stride": self.stride,
            "protocol": self.protocol,
            "trained_on": self.trained_on,
        }
        with atomic_path(path) as tmp:
            torch.save(payload, tmp)

    @classmethod
    def load(cls, path: str | PathLike[str]) -> FGDModel:
        """Reads a model written by :meth:`save` (with ``weights_only=True``).

        Raises:
            CheckpointError: The file is missing, not loadable safely, or not an FGD model.
        """
        payload: Any = load_torch_file(path, "FGD model")
        if not isinstance(payload, dict) or payload.get("format") not in _FORMATS:
            raise CheckpointError(
                f"not an FGD model (expected a file of `cospeech evaluate train-fgd`, "
                f"format {_FORMAT!r})",
                path,
            )
        try:
            if payload["format"] == _FORMAT:
                kind = str(payload["network"])
                if kind not in FGD_NETWORKS:
                    raise ValueError(
                        f"network {kind!r} unknown; expected one of {', '.join(FGD_NETWORKS)}"
                    )
                config = {str(k): int(v) for k, v in dict(payload["config"]).items()}
                net: FGDNetwork = FGD_NETWORKS[kind](**config)
            else:
                net = MotionAutoencoder(
                    int(payload["channels"]),
                    int(payload["window"]),
                    int(payload["latent"]),
                    int(payload["hidden"]),
                )
            net.load_state_dict(payload["state_dict"])
            return cls(
                net,
                payload["mean"].numpy().astype(np.float32),
                payload["std"].numpy().astype(np.float32),
                tuple(str(j) for j in payload["joints"]),
                float(payload["fps"]),
                int(payload["stride"]),
                str(payload.get("protocol", "default")),
                dict(payload.get("trained_on", {})),
            )
        except (KeyError, TypeError, ValueError, RuntimeError, AttributeError) as exc:
            raise CheckpointError(
                f"FGD model is incomplete or inconsistent ({exc})", path
            ) from None


def train_fgd_model(
    natural: Sequence[NDArray[np.floating]],
    joints: Sequence[str],
    window: int = 30,
    stride: int | None = None,
    fps: float = 30.0,
    steps: int = 2000,
    batch_size: int = 64,
    lr: float | None = None,
    latent: int = 32,
    seed: int = 0,
    progress: bool = False,
    network: str = "cospeech",
    protocol: str = "default",
    trained_on: dict[str, Any] | None = None,
) -> tuple[FGDModel, float]:
    """Trains an FGD autoencoder to reconstruct windows of natural motion.

    Args:
        natural: Each ``(F, J, 3)`` global joint positions.
        joints: Their joint names (stored, and checked when the model is used).
        window: Frames per window (30, 60 and 90 are the usual choices).
        stride: Frames between window starts (default 5; ``window // 2`` for ``"genea2022"``,
            as GENEA's ``train_AE.py``).
        fps: The data's frame rate (stored).
        steps: Optimiser steps.
        batch_size: Windows per step.
        lr: Learning rate (default 1e-3; 5e-4 for ``"genea2022"``, as ``train_AE.py``).
        latent: Feature size (``"cospeech"`` only; GENEA's network has 32).
        seed: Seed of initialisation and batch order.
        progress: Show a tqdm bar.
        network: A name of :data:`~cospeech.metrics.fgd_networks.FGD_NETWORKS`.
        protocol: The positions protocol ``natural`` came from (stored).
        trained_on: Provenance stored with the model (the data's folder, clip count...).

    Returns:
        ``(model, final training loss per normalised training window)``: the reconstruction
        MSE for ``"cospeech"``, GENEA's L1 pose + difference loss for ``"genea2022"``.
    """
    from tqdm import tqdm

    if network not in FGD_NETWORKS:
        raise ValueError(f"network {network!r} unknown; expected one of {', '.join(FGD_NETWORKS)}")
    genea = network == "genea2022"
    stride = (max(window // 2, 1) if genea else 5) if stride is None else stride
    lr = (5e-4 if genea else 1e-3) if lr is None else lr
    w = motion_windows(natural, window, stride)
    if len(w) < 2:
        longest = max((len(s) for s in natural), default=0)
        raise InputFileError(
            f"the natural motion gives {len(w)} window(s) of {window} frames (its longest clip "
            f"has {longest}); expected clips long enough for 2 or more (a smaller --window)"
        )
    mean = w.reshape(-1, w.shape[-1]).mean(0)
    # Channels that never move (a fixed joint) get unit scale instead of a division by zero.
    std = w.reshape(-1, w.shape[-1]).std(0)
    std = np.where(std > 1e-6, std, 1.0).astype(np.float32)
    x = torch.from_numpy((w - mean) / std)
    gen = torch.Generator().manual_seed(seed)
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        net = (
            FGD_NETWORKS[network](x.shape[-1], window)
            if genea
            else MotionAutoencoder(x.shape[-1], window, latent)
        )
    opt = net.optimizer(lr)
    net.train()
    size = min(batch_size, len(x))
    for _ in tqdm(range(steps), desc="train FGD autoencoder", disable=not progress):
        loss = net.loss(x[torch.randint(len(x), (size,), generator=gen)])
        opt.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        opt.step()
    net.eval()
    with torch.no_grad():
        losses = [net.loss(c).item() for c in torch.split(x, 512)]
    # GENEA's loss sums over the batch: report it per window, like cospeech's mean.
    final = float(np.sum(losses) / len(x)) if genea else float(np.mean(losses))
    provenance = {"steps": steps, "seed": seed, "windows": len(w), **(trained_on or {})}
    model = FGDModel(
        net, mean.astype(np.float32), std, tuple(joints), fps, stride, protocol, provenance
    )
    return model, final


def file_digest(path: str | PathLike[str]) -> str:
    """The sha256 of a file, hex (how reports name the FGD model they used)."""
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
