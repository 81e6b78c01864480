"""The contract of a network family (:class:`cospeech.models.GestureNetwork`)."""

from __future__ import annotations

import inspect

import torch

from cospeech.errors import GenerationError
from cospeech.models import NETWORKS, GestureNetwork, build_network
from cospeech.parts import part_spec
from cospeech.registry import registered_only
from cospeech.testing.examples import example, expect, spec_round_trip

__all__ = ["check_network"]

IN_DIM, OUT_DIM = 7, 5


def check_network(part: type[GestureNetwork] | GestureNetwork) -> None:
    """Checks a family on a padded batch of two clips (12 and 8 frames).

    - training: ``(B, T, out_dim)`` outputs, zero past each length, and its default loss
      sends gradients into the network;
    - generation (under no-grad, as cospeech runs it): the same shapes, zero past each length,
      the same motion for the same seed, with or without its generation cache, and a clip of
      the padded batch the motion it gets alone;
    - its generation options are keywords of ``generate`` with their defaults, which
      ``check_generation_options`` accepts and each option's parser reads back;
    - a checkpoint's round trip: its spec rebuilds it through the registry (registered parts
      only) and its ``state_dict`` loaded there generates the same motion;
    - it streams the motion it generates for the whole clip, or says in a ``GenerationError``
      that it cannot.

    Args:
        part: The class (built with ``in_dim=7, out_dim=5`` and its
            :meth:`~cospeech.parts.Part.example_args`) or a network of those sizes.

    Raises:
        ContractError: Naming the rule it breaks.
    """
    torch.manual_seed(0)
    net = example(part, in_dim=IN_DIM, out_dim=OUT_DIM)
    name = net.family()
    expect(isinstance(net, GestureNetwork), f"{name}: not a GestureNetwork")
    expect((net.in_dim, net.out_dim) == (IN_DIM, OUT_DIM), f"{name}: in_dim/out_dim not kept")
    generator = torch.Generator().manual_seed(0)
    inputs = torch.randn(2, 12, IN_DIM, generator=generator)
    targets = torch.randn(2, 12, OUT_DIM, generator=generator)
    lengths = torch.tensor([12, 8])

    out = net.train()(inputs, lengths, targets)
    expect(
        out.decoder.shape == out.postnet.shape == targets.shape,
        f"{name}: training outputs {tuple(out.postnet.shape)}; expected {tuple(targets.shape)}",
    )
    expect(not out.postnet[1, 8:].any(), f"{name}: training output past a clip's length")
    total, _ = net.default_loss(3)(out, targets, lengths)
    total.backward()
    expect(
        any(p.grad is not None and p.grad.abs().sum() > 0 for p in net.parameters()),
        f"{name}: its default loss sends no gradient into it",
    )

    net.eval()
    with torch.no_grad():
        cache = net.generation_cache(2)
        gen = net.generate(inputs, lengths, seed=3, keep_alignments=False, cache=cache).postnet
        again = net.generate(inputs, lengths, seed=3).postnet
    expect(gen.shape == targets.shape, f"{name}: generated {tuple(gen.shape)}")
    expect(not gen[1, 8:].any(), f"{name}: generated motion past a clip's length")
    expect(torch.allclose(gen, again, atol=1e-6), f"{name}: another motion for the same seed")
    with torch.no_grad():
        alone = net.generate(inputs[1:, :8], lengths[1:], seed=3).postnet[0]
    gap = float((alone - gen[1, :8]).abs().max())
    expect(
        gap <= 1e-5,
        f"{name}: a clip of a padded batch generates other motion than alone (largest "
        f"difference {gap:.3g}): the padding reaches its valid frames; mask it or pack it",
    )

    parameters = inspect.signature(type(net).generate).parameters
    for option in type(net).declared_generation_options():
        default = parameters[option.name].default
        expect(
            net.generation_options()[option.name] == default,
            f"{name}: option {option.name!r}'s default is not generate()'s",
        )
        if option.command_line and default is not None:
            expect(
                option.parse(str(default)) == default,
                f"{name}: option {option.flag} does not read its default {default!r} back",
            )
    net.check_generation_options(dict(net.generation_options()))

    spec_round_trip(net, NETWORKS)
    with registered_only():
        rebuilt = build_network(part_spec(net))
    rebuilt.load_state_dict(net.state_dict())
    with torch.no_grad():
        theirs = rebuilt.eval().generate(inputs, lengths, seed=3).postnet
    expect(
        torch.allclose(theirs, gen, atol=1e-6),
        f"{name}: rebuilt from its spec and state_dict, it generates other motion",
    )

    try:
        stream = net.stream()
    except GenerationError as exc:
        expect("cannot stream" in str(exc), f"{name}: stream() refused without saying so")
        return
    with torch.no_grad():
        pieces = [stream.push(inputs[0, :5]), stream.push(inputs[0, 5:]), stream.finish()]
        whole = net.generate(inputs[:1], seed=3).postnet[0]
    expect(
        torch.allclose(torch.cat(pieces), whole, atol=1e-5, rtol=1e-5),
        f"{name}: its stream differs from generate() on the whole clip",
    )
