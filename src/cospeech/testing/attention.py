"""The contract of an attention variant (:class:`cospeech.models.tacotron2.attention.Attention`)."""

from __future__ import annotations

import torch
from torch import Tensor

from cospeech.models.tacotron2.attention import ATTENTIONS, Attention
from cospeech.testing.examples import example, expect, padded, spec_round_trip

__all__ = ["check_attention"]

QUERY, MEMORY = 12, 10


def _run(
    attention: Attention, memory: Tensor, lengths: Tensor, queries: Tensor
) -> tuple[Tensor, Tensor]:
    processed = attention.process_memory(memory)
    state = attention.init_state(memory, lengths)
    contexts, weights = [], []
    for t in range(queries.shape[1]):
        c, w, state = attention(queries[:, t], memory, processed, state, t, lengths)
        contexts.append(c)
        weights.append(w)
    return torch.stack(contexts, 1), torch.stack(weights, 1)


def check_attention(part: type[Attention] | Attention) -> None:
    """Checks an attention variant, in training and in eval mode.

    - contexts ``(B, T_out, D)`` and weights ``(B, T_out, T_in)``, finite;
    - weights sum to 1 and are 0 on padded frames;
    - an item of a padded batch gets what it gets alone;
    - in training, gradients reach every parameter and the queries;
    - its spec rebuilds it, and its ``state_dict`` loaded into a new one gives its results.

    Args:
        part: The class (built with ``query_dim=12, memory_dim=10`` and its
            :meth:`~cospeech.parts.Part.example_args`) or a part of those sizes.

    Raises:
        ContractError: Naming the rule it breaks.
    """
    torch.manual_seed(0)
    attention = example(part, query_dim=QUERY, memory_dim=MEMORY).double()
    name = type(attention).__name__
    memory, lengths = padded(3, 17, MEMORY)
    frames = memory.shape[1]
    for training in (True, False):
        attention.train(training)
        mode = "training" if training else "eval"
        queries = torch.randn(3, frames, QUERY, dtype=torch.float64, requires_grad=True)
        contexts, weights = _run(attention, memory, lengths, queries)
        expect(
            contexts.shape == (3, frames, MEMORY) and weights.shape == (3, frames, frames),
            f"{name} ({mode}): contexts {tuple(contexts.shape)} and weights "
            f"{tuple(weights.shape)}; expected (B, T_out, D) and (B, T_out, T_in)",
        )
        expect(
            bool(torch.isfinite(contexts).all() and torch.isfinite(weights).all()),
            f"{name} ({mode}): contexts or weights not finite",
        )
        ones = torch.ones(3, frames, dtype=torch.float64)
        expect(
            torch.allclose(weights.sum(-1), ones, atol=1e-8),
            f"{name} ({mode}): weights do not sum to 1 over the memory",
        )
        for b, n in enumerate(lengths.tolist()):
            expect(not weights[b, :, n:].any(), f"{name} ({mode}): weight on padded frames")
            alone_c, alone_w = _run(
                attention, memory[b : b + 1, :n], lengths[b : b + 1], queries[b : b + 1]
            )
            expect(
                torch.allclose(alone_c[0], contexts[b], atol=1e-10, rtol=0)
                and torch.allclose(alone_w[0], weights[b, :, :n], atol=1e-10, rtol=0),
                f"{name} ({mode}): item {b} of a padded batch differs from the item alone",
            )
        if training:
            total = contexts.sum() + (weights * torch.arange(frames)).sum()
            total.backward()  # type: ignore[no-untyped-call]
            missing = [
                n for n, p in attention.named_parameters() if p.grad is None or not p.grad.any()
            ]
            expect(not missing, f"{name}: no gradient reaches {missing}")
            grad = queries.grad
            expect(grad is not None and bool(grad.any()), f"{name}: no gradient to the queries")
    spec_round_trip(attention, ATTENTIONS)
    clone = example(type(attention), query_dim=QUERY, memory_dim=MEMORY).double().eval()
    clone.load_state_dict(attention.state_dict())
    queries = torch.randn(3, frames, QUERY, dtype=torch.float64)
    with torch.no_grad():
        theirs = _run(clone, memory, lengths, queries)[0]
        ours = _run(attention, memory, lengths, queries)[0]
    expect(torch.equal(theirs, ours), f"{name}: its state_dict does not rebuild its results")
