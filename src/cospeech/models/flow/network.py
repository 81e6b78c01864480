"""``FlowGesture``: a non-autoregressive conditional flow-matching (rectified flow) family.

Training draws a flow time ``t`` and noise ``x0`` per clip and regresses the velocity
``x1 - x0`` at ``x_t = (1 - t) x0 + t x1`` (``x1``: the motion), with the speech condition
dropped for some clips (classifier-free guidance) and the first frames of some clips given as
seed poses. Generation integrates the velocity from noise to motion with an ODE solver chosen
at the call (steps, solver, guidance); a clip is generated in one pass, or in overlapping
windows of which each continues the last frames of the one before as its seed poses.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import torch
from torch import Tensor

from cospeech.config import instantiate
from cospeech.errors import ConfigError, GenerationOptionError
from cospeech.models.base import NETWORKS, GestureNetwork
from cospeech.models.flow.solvers import SOLVERS, ODESolver
from cospeech.models.flow.velocity import VelocityTransformer
from cospeech.nn.attention.base import length_mask
from cospeech.nn.output import GestureOutput
from cospeech.options import check_range

if TYPE_CHECKING:
    from cospeech.losses import WeightedSum

__all__ = ["FlowGesture", "FlowOutput"]


@dataclass
class FlowOutput(GestureOutput):
    """A flow network's training output: the motion estimate and the velocities.

    ``decoder`` and ``postnet`` both hold the estimate of the clean motion at the drawn time,
    ``x_t + (1 - t) v``, so motion-space loss terms apply to it.

    Args:
        velocity: ``(B, T, C)`` predicted velocity, zero past each length.
        velocity_target: ``(B, T, C)`` the flow's velocity ``x1 - x0``, zero past each length.
    """

    velocity: Tensor | None = None
    velocity_target: Tensor | None = None


@NETWORKS.register("flow")
class FlowGesture(GestureNetwork):
    """Speech features to motion by a rectified flow with a local-attention transformer.

    Args:
        in_dim: Input features per frame (427 for GENEA 2022; the dyadic inputs for 2023).
        out_dim: Motion channels.
        dim: Transformer width.
        layers: Transformer blocks.
        heads: Attention heads.
        radius: Frames either side a frame attends to in each block.
        ff_dim: Feed-forward width.
        conv_kernel: Depthwise convolution width (odd).
        dropout: Dropout in the blocks and on the condition.
        p_uncond: Probability of training a clip without its speech condition (classifier-free
            guidance needs it above 0).
        p_seed: Probability of giving a clip's first frames as seed poses in training.
        seed_frames: Most seed frames given in training (drawn from 1 to it): the longest
            ``overlap`` windowed generation may use.
    """

    generation_option_names = ("steps", "solver", "guidance", "window", "overlap")

    def __init__(
        self,
        in_dim: int = 427,
        out_dim: int = 78,
        dim: int = 256,
        layers: int = 6,
        heads: int = 4,
        radius: int = 32,
        ff_dim: int = 1024,
        conv_kernel: int = 5,
        dropout: float = 0.1,
        p_uncond: float = 0.1,
        p_seed: float = 0.5,
        seed_frames: int = 30,
    ) -> None:
        super().__init__()
        for name, value in (("in_dim", in_dim), ("out_dim", out_dim), ("dim", dim)):
            check_range(f"model.network.{name}", value, 1, 1_000_000, whole=True)
        check_range("model.network.layers", layers, 1, 1000, whole=True)
        check_range("model.network.heads", heads, 1, dim, whole=True)
        check_range("model.network.radius", radius, 1, 100_000, whole=True)
        check_range("model.network.seed_frames", seed_frames, 1, 100_000, whole=True)
        check_range("model.network.dropout", dropout, 0, 1)
        check_range("model.network.p_uncond", p_uncond, 0, 1)
        check_range("model.network.p_seed", p_seed, 0, 1)
        if dim % heads:
            raise ConfigError(f"model.network.dim ({dim}) must be a multiple of heads ({heads})")
        self.in_dim, self.out_dim = in_dim, out_dim
        self.p_uncond, self.p_seed, self.seed_frames = p_uncond, p_seed, seed_frames
        self.velocity = VelocityTransformer(
            in_dim, out_dim, dim, layers, heads, radius, ff_dim, conv_kernel, dropout
        )

    def default_loss(self, root_channels: int) -> WeightedSum:
        """The flow-matching loss (velocity MSE); the root needs no term of its own."""
        from cospeech.losses import WeightedSum
        from cospeech.models.flow.loss import FlowMatchingLoss

        return WeightedSum({"flow_matching": FlowMatchingLoss()})

    # -- training ---------------------------------------------------------------------------
    def forward(
        self,
        inputs: Tensor,
        lengths: Tensor,
        targets: Tensor,
        teacher_forcing: float = 1.0,
        generator: torch.Generator | None = None,
    ) -> FlowOutput:
        """One flow-matching pass: velocities at a random time of each clip's flow.

        Args:
            inputs: ``(B, T, in_dim)`` features.
            lengths: ``(B,)`` valid frames.
            targets: ``(B, T, out_dim)`` motion (best z-scored: the noise is unit Gaussian).
            teacher_forcing: Must be 1: a flow has no decoder to feed.
            generator: Random source of the times, noise, dropped conditions and seeds.
        """
        if teacher_forcing != 1.0:
            raise ConfigError(
                f"model.teacher_forcing: {teacher_forcing}; the flow family has no teacher "
                "forcing (it is not autoregressive), leave it at 1"
            )
        batch, frames, _ = targets.shape
        device, dtype = targets.device, targets.dtype
        valid = length_mask(lengths, frames)
        t = torch.rand(batch, generator=generator, device=device, dtype=dtype)
        noise = torch.randn(targets.shape, generator=generator, device=device, dtype=dtype)
        drop = torch.rand(batch, generator=generator, device=device) < self.p_uncond
        seeded = torch.rand(batch, generator=generator, device=device) < self.p_seed
        count = torch.randint(1, self.seed_frames + 1, (batch,), generator=generator, device=device)
        count = torch.where(seeded, count, 0)
        seed_mask = (torch.arange(frames, device=device)[None] < count[:, None])[..., None]
        x = (1 - t)[:, None, None] * noise + t[:, None, None] * targets
        condition = self.velocity.encode_condition(inputs, drop)
        v = self.velocity(
            x, t, condition, targets, seed_mask.to(dtype), valid, self.velocity.bias(valid)
        )
        keep = valid[..., None].to(dtype)
        estimate = (x + (1 - t)[:, None, None] * v) * keep
        return FlowOutput(estimate, estimate, None, v * keep, (targets - noise) * keep)

    # -- generation -------------------------------------------------------------------------
    @torch.no_grad()
    def generate(
        self,
        inputs: Tensor,
        lengths: Tensor | None = None,
        *,
        seed: int | None = None,
        keep_alignments: bool = True,
        cache: Any = None,
        steps: int = 10,
        solver: str | ODESolver = "euler",
        guidance: float = 1.0,
        window: int | None = None,
        overlap: int | None = None,
        **options: Any,
    ) -> GestureOutput:
        """Motion for a padded batch, integrated from noise.

        Args:
            inputs: ``(B, T, in_dim)`` features.
            lengths: ``(B,)`` valid frames (default: all ``T``).
            seed: Seed of the noise (None: torch's global generator).
            keep_alignments: Unused: a flow network has no alignments.
            cache: Unused.
            steps: Solver steps from noise to motion.
            solver: An ODE solver or its alias (``euler``, ``midpoint``).
            guidance: Classifier-free guidance scale: 1 the conditional velocity alone, 0 the
                unconditional alone, above 1 stronger speech conditioning (two passes a step).
            window: Frames per window, or None for the whole clip in one pass.
            overlap: Frames each window continues from the one before (default and most: the
                network's ``seed_frames``).
            **options: None: any other name is refused.
        """
        chosen = self.check_generation_options(
            {"steps": steps, "solver": solver, "guidance": guidance, "window": window,
             "overlap": overlap, **options}
        )  # fmt: skip
        ode, overlap = chosen["solver"], chosen["overlap"]
        batch, frames, _ = inputs.shape
        if lengths is None:
            lengths = torch.full((batch,), frames, dtype=torch.long, device=inputs.device)
        # One generator per clip, so a clip gets the same noise, and motion, in any batch.
        generators = None
        if seed is not None:
            generators = [
                torch.Generator(device=inputs.device).manual_seed(seed) for _ in range(batch)
            ]
        motion = inputs.new_zeros(batch, frames, self.out_dim)
        for start, stop in _windows(frames, window, overlap):
            given = 0 if start == 0 else overlap
            seed_mask = torch.zeros(
                batch, stop - start, 1, dtype=inputs.dtype, device=inputs.device
            )
            seed_mask[:, :given] = 1
            span = (lengths - start).clamp(0, stop - start)
            motion[:, start:stop] = self._sample(
                inputs[:, start:stop], span, motion[:, start:stop], seed_mask, steps, ode,
                guidance, generators,
            )  # fmt: skip
        motion = motion * length_mask(lengths, frames)[..., None].to(motion.dtype)
        return GestureOutput(motion, motion, None)

    def check_generation_options(self, options: Mapping[str, Any]) -> dict[str, Any]:
        """The options with their values checked; the solver built, the overlap filled in.

        Raises:
            GenerationOptionError: Naming the option that is unknown or out of range.
        """
        chosen = {**self.generation_options(), **super().check_generation_options(options)}
        if chosen["overlap"] is None:
            chosen["overlap"] = self.seed_frames

        def whole(value: Any, low: int, high: float) -> bool:
            return isinstance(value, int) and not isinstance(value, bool) and low <= value <= high

        overlap, window, guidance = chosen["overlap"], chosen["window"], chosen["guidance"]
        checks = (
            ("steps", whole(chosen["steps"], 1, 100_000), "a whole number of steps, 1 or more"),
            ("guidance", isinstance(guidance, int | float) and math.isfinite(guidance),
             "a finite number"),
            ("overlap", whole(overlap, 1, self.seed_frames),
             f"1 to the network's seed_frames ({self.seed_frames}) frames"),
            ("window", window is None or whole(window, overlap + 1, math.inf),
             f"more frames than the overlap ({overlap}), or none for one pass"),
        )  # fmt: skip
        for name, ok, expected in checks:
            if not ok:
                raise GenerationOptionError(
                    f"{name}: expected {expected}, got {chosen[name]!r}", name
                )
        if not isinstance(chosen["solver"], ODESolver):
            try:
                chosen["solver"] = instantiate(chosen["solver"], SOLVERS, field="solver")
            except ConfigError as exc:
                raise GenerationOptionError(str(exc), "solver") from exc
        return chosen

    def _sample(
        self,
        features: Tensor,
        lengths: Tensor,
        seed: Tensor,
        seed_mask: Tensor,
        steps: int,
        solver: ODESolver,
        guidance: float,
        generators: list[torch.Generator] | None,
    ) -> Tensor:
        """One window: noise integrated to motion, the seed frames kept on their flow path."""
        net = self.velocity
        batch = features.shape[0]
        valid = length_mask(lengths, features.shape[1])
        bias = net.bias(valid)
        noise = _noise(seed, lengths, generators)
        conditional = unconditional = net.encode_condition(features)
        if guidance != 1.0:
            dropped = torch.ones(batch, dtype=torch.bool, device=features.device)
            unconditional = net.encode_condition(features, dropped)
        if guidance not in (0.0, 1.0):  # both velocities in one pass of a doubled batch
            doubled = [torch.cat([b, b]) for b in bias]
            both = torch.cat([conditional, unconditional])
            seed2, mask2, valid2 = (torch.cat([v, v]) for v in (seed, seed_mask, valid))

        def velocity(x: Tensor, t: float) -> Tensor:
            if guidance in (0.0, 1.0):
                condition = conditional if guidance == 1.0 else unconditional
                times = x.new_full((batch,), t)
                return net(x, times, condition, seed, seed_mask, valid, bias)
            times = x.new_full((2 * batch,), t)
            v = net(torch.cat([x, x]), times, both, seed2, mask2, valid2, doubled)
            v_cond, v_uncond = v.chunk(2)
            return v_uncond + guidance * (v_cond - v_uncond)

        known = seed_mask.bool()
        x = noise
        for i in range(steps):
            t = i / steps
            x = torch.where(known, (1 - t) * noise + t * seed, x)
            x = solver.step(velocity, x, t, 1.0 / steps)
        x = torch.where(known, seed, x)
        return x * valid[..., None].to(x.dtype)


def _noise(like: Tensor, lengths: Tensor, generators: list[torch.Generator] | None) -> Tensor:
    """Unit Gaussian noise shaped ``like``: each clip's valid frames from its own generator."""
    if generators is None:
        return torch.randn_like(like)
    noise = torch.zeros_like(like)
    for item, (count, generator) in enumerate(zip(lengths.tolist(), generators, strict=True)):
        if count > 0:
            shape = (count, like.shape[-1])
            noise[item, :count] = torch.randn(
                shape, generator=generator, device=like.device, dtype=like.dtype
            )
    return noise


def _windows(frames: int, window: int | None, overlap: int) -> list[tuple[int, int]]:
    """``(start, stop)`` of each window; each after the first starts ``overlap`` frames back."""
    if window is None or window >= frames:
        return [(0, frames)]
    spans, start = [], 0
    while True:
        stop = min(start + window, frames)
        spans.append((start, stop))
        if stop == frames:
            return spans
        start = stop - overlap
