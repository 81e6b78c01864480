"""Import of checkpoints of the seed's repository (cjerry1243/Tacotron2-SpeechGesture).

Its parameters carry other names (``...linear_layer.weight``, ``convolutions.0.1.running_mean``)
and its stop-token layer, which cospeech does not have; layouts are otherwise the same (the
seed's channels-first tensors only meet the weights through Conv1d, whose layout both share).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from os import PathLike
from typing import Any

from torch import Tensor

from cospeech.checkpoint import load_torch_file
from cospeech.errors import CheckpointError
from cospeech.models.tacotron2.attention import LocalityConstrainedAttention
from cospeech.models.tacotron2.layers import Encoder, PaddingMasked, Postnet
from cospeech.models.tacotron2.network import Tacotron2Gesture

__all__ = [
    "ReferenceCheckpointError",
    "SeedPaddingTacotron2Gesture",
    "from_reference_checkpoint",
    "translate_state_dict",
]


class ReferenceCheckpointError(CheckpointError):
    """A checkpoint does not match the seed's Tacotron2."""


class _KeepPadding(PaddingMasked):
    def mask_padding(self, x: Tensor, valid: Tensor) -> Tensor:
        return x  # the seed's convolutions read whatever lies past the length


class _SeedPaddingEncoder(_KeepPadding, Encoder):
    pass


class _SeedPaddingPostnet(_KeepPadding, Postnet):
    pass


class SeedPaddingTacotron2Gesture(Tacotron2Gesture):
    """:class:`Tacotron2Gesture` computing padded batches exactly as the seed's code does.

    The seed's convolutions read the previous layer's values past each length (bias and
    BatchNorm make them nonzero), and its postnet reads the decoder's outputs past each length
    (its ``parse_output`` zeroes them only afterwards), so a padded item's output depends on its
    padding. The seed never meets this (it trains on equal-length crops and generates one clip
    at a time); cospeech zeroes the padding instead, so that batched generation equals one clip
    at a time. For a batch of equal lengths, or of one, the two classes give the same numbers.
    This one exists to show parity on padded batches.
    """

    encoder_class = _SeedPaddingEncoder
    postnet_class = _SeedPaddingPostnet

    def refine(self, decoded: Tensor, lengths: Tensor, valid: Tensor) -> Tensor:  # noqa: D102
        return decoded + self.postnet(decoded, lengths)  # the seed's unmasked decoder output


# (pattern in the seed's names, replacement in cospeech's)
_RENAMES = [
    (r"^(encoder|decoder)\.prenet\.layers\.(\d+)\.linear_layer\.", r"\1.prenet.layers.\2."),
    (r"^(encoder|postnet)\.convolutions\.(\d+)\.0\.conv\.", r"\1.convolutions.\2.conv."),
    (r"^(encoder|postnet)\.convolutions\.(\d+)\.1\.", r"\1.convolutions.\2.norm."),
    (r"^decoder\.attention_layer\.query_layer\.linear_layer\.", "decoder.attention.query."),
    (r"^decoder\.attention_layer\.memory_layer\.linear_layer\.", "decoder.attention.memory."),
    (r"^decoder\.attention_layer\.v\.linear_layer\.", "decoder.attention.v."),
    (
        r"^decoder\.attention_layer\.location_layer\.location_conv\.conv\.",
        "decoder.attention.location_conv.",
    ),
    (
        r"^decoder\.attention_layer\.location_layer\.location_dense\.linear_layer\.",
        "decoder.attention.location_dense.",
    ),
    (r"^decoder\.linear_projection\.linear_layer\.", "decoder.projection."),
]
_DROPPED = re.compile(r"^decoder\.gate_layer\.")  # the stop token; cospeech has none


def translate_state_dict(state: Mapping[str, Tensor]) -> dict[str, Tensor]:
    """The seed's parameter names -> cospeech's (the stop-token layer dropped)."""
    out = {}
    for key, value in state.items():
        key = key.removeprefix("module.")  # DataParallel checkpoints
        if _DROPPED.match(key):
            continue
        for pattern, replacement in _RENAMES:
            key = re.sub(pattern, replacement, key)
        out[key] = value
    return out


def _sizes(state: Mapping[str, Tensor]) -> dict[str, int]:
    def shape(key: str) -> tuple[int, ...]:
        if key not in state:
            raise ReferenceCheckpointError(f"not a checkpoint of the seed's Tacotron2: no {key!r}")
        return tuple(state[key].shape)

    encoder_dim, in_dim = shape("encoder.prenet.layers.0.weight")
    out_dim = shape("decoder.projection.weight")[0]
    n_filters, _, kernel = shape("decoder.attention.location_conv.weight")
    return {
        "in_dim": in_dim,
        "out_dim": out_dim,
        "encoder_dim": encoder_dim,
        "encoder_convolutions": sum(
            1 for k in state if re.match(r"encoder\.convolutions\.\d+\.conv\.weight$", k)
        ),
        "encoder_kernel": shape("encoder.convolutions.0.conv.weight")[2],
        "prenet_dim": shape("decoder.prenet.layers.0.weight")[0],
        "attention_rnn_dim": shape("decoder.attention_rnn.weight_hh")[1],
        "decoder_rnn_dim": shape("decoder.decoder_rnn.weight_hh")[1],
        "attention_dim": shape("decoder.attention.v.weight")[1],
        "n_filters": n_filters,
        "kernel_size": kernel,
        "postnet_channels": shape("postnet.convolutions.0.conv.weight")[0],
        "postnet_convolutions": sum(
            1 for k in state if re.match(r"postnet\.convolutions\.\d+\.conv\.weight$", k)
        ),
        "postnet_kernel": shape("postnet.convolutions.0.conv.weight")[2],
    }


def from_reference_checkpoint(
    checkpoint: str | PathLike[str] | Mapping[str, Any],
    window: int = 30,
    model_class: type[Tacotron2Gesture] = Tacotron2Gesture,
    **overrides: Any,
) -> Tacotron2Gesture:
    """A :class:`Tacotron2Gesture` holding the weights of a seed checkpoint.

    Args:
        checkpoint: A path (loaded with ``weights_only=True``), a ``{"state_dict": ...}``
            mapping, or a bare state dict, with the seed's parameter names.
        window: The locality window ``W`` (not stored in the weights; the seed's is 30).
        model_class: The class built (:class:`SeedPaddingTacotron2Gesture` for the seed's
            arithmetic on padded batches).
        **overrides: Other :class:`Tacotron2Gesture` arguments (sizes are read from the
            weights).

    Raises:
        ReferenceCheckpointError: Listing missing, unexpected and differently shaped keys.
    """
    if isinstance(checkpoint, (str, PathLike)):
        checkpoint = load_torch_file(checkpoint)
    if not isinstance(checkpoint, Mapping):
        raise ReferenceCheckpointError("expected a state dict or a mapping with 'state_dict'")
    state = checkpoint.get("state_dict", checkpoint)
    translated = translate_state_dict(state)
    sizes = _sizes(translated)
    attention = LocalityConstrainedAttention(
        sizes["attention_rnn_dim"],
        sizes["encoder_dim"],
        sizes.pop("attention_dim"),
        sizes.pop("n_filters"),
        sizes.pop("kernel_size"),
        window=window,
    )
    model = model_class(**{**sizes, "attention": attention, **overrides})
    expected = model.state_dict()
    missing = sorted(set(expected) - set(translated))
    unexpected = sorted(set(translated) - set(expected))
    shapes = sorted(
        f"{k}: checkpoint {tuple(translated[k].shape)}, model {tuple(expected[k].shape)}"
        for k in set(expected) & set(translated)
        if tuple(translated[k].shape) != tuple(expected[k].shape)
    )
    if missing or unexpected or shapes:
        parts = []
        for title, items in (("missing", missing), ("unexpected", unexpected), ("shape", shapes)):
            if items:
                parts.append(
                    f"{title}: " + ", ".join(items[:10]) + (" ..." if len(items) > 10 else "")
                )
        raise ReferenceCheckpointError(
            "checkpoint does not match the seed's Tacotron2; " + "; ".join(parts)
        )
    model.load_state_dict(translated)
    return model
