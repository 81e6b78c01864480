"""Int8 dynamic quantisation of a model for CPU generation.

Generation at batch one is bound by reading the decoder cells' weights every step (71 MB in
fp32 at the preset's size); int8 weights are a quarter of that. PyTorch's dynamic quantisation
(``torch.ao.quantization.quantize_dynamic``: weights stored as int8 with one scale per tensor,
activations quantised on the fly at each call) covers ``nn.Linear`` and ``nn.LSTMCell``, which
hold almost all of the decoder's weights; the encoder's convolutions and
BiLSTM, which run once per clip, stay in float. Outputs differ from fp32 by the quantisation
error; ``benchmarks/bench_generate.py`` reports it.
"""

from __future__ import annotations

import copy
import warnings
from typing import TypeVar

import torch
from torch import nn

__all__ = ["QUANTIZATIONS", "quantize"]

QUANTIZATIONS = ("int8",)

M = TypeVar("M", bound=nn.Module)


def quantize(model: M, mode: str = "int8") -> M:
    """A copy of ``model`` for CPU inference with int8 weights in its linear layers and cells.

    Args:
        model: A float model (left unchanged).
        mode: ``"int8"`` (the only mode so far).

    Raises:
        ValueError: For an unknown mode.
    """
    if mode not in QUANTIZATIONS:
        raise ValueError(f"quantization must be one of {QUANTIZATIONS}, got {mode!r}")
    model = copy.deepcopy(model).eval().cpu()
    # The encoder runs once per clip: keep its layers in float.
    encoder = getattr(model, "encoder", None)
    skip = {id(m) for m in encoder.modules()} if isinstance(encoder, nn.Module) else set()
    targets = {
        name
        for name, module in model.named_modules()
        if isinstance(module, nn.Linear | nn.LSTMCell) and id(module) not in skip
    }
    with warnings.catch_warnings():
        # torch.ao.quantization announces its move to torchao; the API still works.
        warnings.simplefilter("ignore", DeprecationWarning)
        warnings.simplefilter("ignore", UserWarning)
        return torch.ao.quantization.quantize_dynamic(  # type: ignore[no-untyped-call]
            model, targets, dtype=torch.qint8
        )
