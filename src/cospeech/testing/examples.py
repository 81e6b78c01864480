"""What the contract checks run parts on: small examples of the parts and of their inputs."""

from __future__ import annotations

from typing import Any, TypeVar

import numpy as np
import torch

from cospeech.config import instantiate
from cospeech.data.clip import Clip
from cospeech.data.synthetic import SyntheticSpeaker, synthesize_dyadic
from cospeech.data.transcript import parse_transcript
from cospeech.motion import Motion, genea_skeleton, smooth_random_motion
from cospeech.parts import Part, part_spec
from cospeech.registry import registered_only

__all__ = ["ContractError", "example", "expect", "sample_clip", "sample_motion", "spec_round_trip"]

P = TypeVar("P", bound=Part)

# Each kind's registry as its module exports it, for the message that says how to register.
_REGISTRY_NAMES = {
    "attention": "ATTENTIONS",
    "loss term": "LOSSES",
    "feature extractor": "FEATURES",
    "motion representation": "REPRESENTATIONS",
    "network": "NETWORKS",
    "transcriber": "TRANSCRIBERS",
}


class ContractError(AssertionError):
    """A part does not keep its kind's contract; the message says which rule and how."""


def expect(condition: bool, message: str) -> None:
    """Raises :class:`ContractError` with ``message`` unless ``condition`` (kept under ``-O``)."""
    if not condition:
        raise ContractError(message)


def example(part: type[P] | P, **sizes: Any) -> P:
    """``part`` itself, or its class built from :meth:`~cospeech.parts.Part.example_args`.

    Args:
        part: A part, or a part's class.
        **sizes: What the part's kind gives it (an attention's ``query_dim`` and
            ``memory_dim``, a network's ``in_dim`` and ``out_dim``); they win over the
            example's.
    """
    if isinstance(part, Part):
        return part
    return part(**{**part.example_args(), **sizes})


def spec_round_trip(part: Part, registry: Any) -> None:
    """The part's spec rebuilds a part of its class with the same spec.

    Raises:
        ContractError: If it does not.
    """
    name = type(part).__name__
    expect(
        registry.is_registered(type(part)),
        f"{name} is not registered: register it (@{_REGISTRY_NAMES.get(registry.kind, 'REGISTRY')}"
        ".register('my_alias'), in the module your package's 'cospeech.parts' entry point "
        "imports); checkpoints and recipes from files build registered parts only",
    )
    spec = part_spec(part)
    with registered_only():  # as a checkpoint's spec is built
        again = instantiate(spec, registry)
    expect(type(again) is type(part), f"{name}: its spec {spec} rebuilds a {type(again)}")
    expect(part_spec(again) == spec, f"{name}: its spec {spec} rebuilds {part_spec(again)}")


def sample_clip(seconds: float = 2.0, seed: int = 0) -> Clip:
    """A synthetic clip: speech, a transcript, speaker 1, motion, and an interlocutor's."""
    (audio, rows, motion), (other_audio, other_rows, other_motion) = synthesize_dyadic(
        seconds, SyntheticSpeaker.make(0, 3), SyntheticSpeaker.make(1, 3), seed
    )
    other = Clip(other_audio, 44100, _words(other_rows), 2, other_motion, "interlocutor")
    return Clip(audio, 44100, _words(rows), 1, motion, "sample", interlocutor=other)


def sample_motion(frames: int = 60, seed: int = 0) -> Motion:
    """Smooth random motion on the GENEA 2022 skeleton at 30 fps."""
    return smooth_random_motion(genea_skeleton(), frames, 30.0, seed)


def _words(rows: list[tuple[float, float, str]]) -> Any:
    return parse_transcript("".join(f"{a:.3f}\t{b:.3f}\t{w}\n" for a, b, w in rows))


def padded(batch: int, frames: int, dim: int, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """``(batch, frames, dim)`` random float64 values and lengths from ``frames`` down to 1."""
    generator = torch.Generator().manual_seed(seed)
    values = torch.randn(batch, frames, dim, generator=generator, dtype=torch.float64)
    lengths = torch.tensor(np.linspace(frames, 1, batch).round().astype(np.int64))
    return values, lengths
