"""The flow family's networks: non-autoregressive conditional flow matching (rectified flow).

Training draws a flow time ``t`` and noise ``x0`` per clip and, at ``x_t = (1 - t) x0 + t x1``
(``x1``: the motion), asks the network for the clean motion (:class:`FlowGesture`, as motion
diffusion models predict the signal) or for the velocity ``x1 - x0``
(:class:`VelocityFlowGesture`); the two define the same flow, ``v = (x1 - x_t) / (1 - t)``. The
speech condition is dropped for some clips (classifier-free guidance) and the first frames of
some clips are given as seed poses. Generation integrates the velocity from noise to motion
with an ODE solver chosen at the call (steps, solver, guidance); a clip is generated in one
pass, or in overlapping windows of which each continues the last frames of the one before: it
is given the first half of the overlap as seed poses and fades from the old frames to its own
over the second half.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import torch
import torch.nn.functional as F
from torch import Tensor

from cospeech.config import instantiate
from cospeech.errors import ConfigError, GenerationOptionError
from cospeech.models.base import NETWORKS, GenerationOption, GestureNetwork, data_size
from cospeech.models.flow.solvers import SOLVERS, ODESolver
from cospeech.models.flow.transformer import FlowTransformer
from cospeech.nn.masks import length_mask
from cospeech.nn.output import GestureOutput
from cospeech.options import check_range, count, real

if TYPE_CHECKING:
    from cospeech.losses import WeightedSum

__all__ = ["FlowGesture", "FlowOutput", "VelocityFlowGesture"]


@dataclass
class FlowOutput(GestureOutput):
    """A flow network's training output: the motion estimate, and the velocities if predicted.

    ``decoder`` and ``postnet`` both hold the estimate of the clean motion at the drawn time,
    so motion-space loss terms (``pose_mse``, ``velocity``, ...) apply to it.

    Args:
        velocity: ``(B, T, C)`` predicted velocity, zero past each length; None where the
            network predicts the motion (its velocity is unbounded as ``t`` nears 1).
        velocity_target: ``(B, T, C)`` the flow's velocity ``x1 - x0``, zero past each length.
    """

    velocity: Tensor | None = None
    velocity_target: Tensor | None = None


@NETWORKS.register("flow")
class FlowGesture(GestureNetwork):
    """Speech features to motion by a rectified flow with a local-attention transformer.

    The network predicts the clean motion at every flow time (its loss: ``pose_mse`` on it), so
    the last step of a solver lands on the network's own estimate, smooth as the motion it
    learned, rather than on noise the velocity failed to cancel. A subclass changes what it
    predicts by :meth:`training_output` and :meth:`velocity_of`
    (:class:`VelocityFlowGesture`).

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

    @classmethod
    def example_args(cls) -> dict[str, Any]:  # noqa: D102
        return {"dim": 16, "layers": 1, "heads": 2, "radius": 4, "ff_dim": 16, "seed_frames": 4}

    generation_option_specs = (
        GenerationOption("steps", count(1, 10**5), "ODE solver steps (10)"),
        GenerationOption("solver", str, "ODE solver: euler (default), midpoint, or your own"),
        GenerationOption(
            "guidance",
            real(0, 1e3),
            "classifier-free guidance scale: 1 the speech-conditioned prediction alone, 0 none "
            "of the speech, above 1 stronger",
        ),
        GenerationOption("window", count(2, 10**7), "frames per window (default: one pass)"),
        GenerationOption("overlap", count(1, 10**5), "frames a window continues (seed_frames)"),
    )

    def __init__(
        self,
        in_dim: int | None = 427,
        out_dim: int | None = 78,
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
        in_dim, out_dim = data_size("in_dim", in_dim), data_size("out_dim", out_dim)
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
        self.transformer = FlowTransformer(
            in_dim, out_dim, dim, layers, heads, radius, ff_dim, conv_kernel, dropout
        )

    def default_loss(self, root_channels: int) -> WeightedSum:
        """The motion estimate's MSE; the root needs no term of its own."""
        from cospeech.losses import PoseMSELoss, WeightedSum

        return WeightedSum({"pose_mse": PoseMSELoss()})

    def training_output(
        self, prediction: Tensor, x: Tensor, t: Tensor, noise: Tensor, targets: Tensor
    ) -> FlowOutput:
        """The training output from the network's ``prediction`` at ``x`` (all ``(B, T, C)``).

        Args:
            prediction: The transformer's output.
            x: The motion at flow times ``t``.
            t: ``(B,)`` the flow times.
            noise: The flow's start ``x0``.
            targets: Its end ``x1``, the motion.
        """
        return FlowOutput(prediction, prediction, None)

    def velocity_of(self, prediction: Tensor, x: Tensor, t: float) -> Tensor:
        """The flow's velocity at ``x`` and time ``t`` from the network's ``prediction``."""
        return (prediction - x) / max(1.0 - t, 1e-3)  # a solver never asks at t = 1 itself

    # -- training ---------------------------------------------------------------------------
    def forward(
        self,
        inputs: Tensor,
        lengths: Tensor,
        targets: Tensor,
        teacher_forcing: float = 1.0,
        generator: torch.Generator | None = None,
    ) -> FlowOutput:
        """One flow-matching pass: the prediction at a random time of each clip's flow.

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
        net = self.transformer
        condition = net.encode_condition(inputs, drop)
        prediction = net(x, t, condition, targets, seed_mask.to(dtype), valid, net.bias(valid))
        keep = valid[..., None].to(dtype)
        return self.training_output(prediction, x * keep, t, noise * keep, targets * keep)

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
            # A window after the first is given the first half of its overlap as seed poses and
            # fades from the old frames to its own over the second half: where the seeds end,
            # its motion bends a little, and the old frames still carry the motion there.
            given = 0 if start == 0 else max(1, overlap // 2)
            seed_mask = torch.zeros(
                batch, stop - start, 1, dtype=inputs.dtype, device=inputs.device
            )
            seed_mask[:, :given] = 1
            span = (lengths - start).clamp(0, stop - start)
            new = self._sample(
                inputs[:, start:stop], span, motion[:, start:stop], seed_mask, steps, ode,
                guidance, generators,
            )  # fmt: skip
            if start:
                old = motion[:, start : start + overlap]
                fade = F.pad(_smootherstep(overlap - given, inputs), (given, 0))[None, :, None]
                new[:, :overlap] = (1 - fade) * old + fade * new[:, :overlap]
            motion[:, start:stop] = new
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
            ("guidance", isinstance(guidance, int | float) and math.isfinite(guidance)
             and guidance >= 0, "a finite number, 0 or more"),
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
        """One window: noise integrated to motion, given the seed poses where ``seed_mask``."""
        net = self.transformer
        batch = features.shape[0]
        valid = length_mask(lengths, features.shape[1])
        bias = net.bias(valid)
        noise = _noise(seed, lengths, generators)
        conditional = unconditional = net.encode_condition(features)
        if guidance != 1.0:
            dropped = torch.ones(batch, dtype=torch.bool, device=features.device)
            unconditional = net.encode_condition(features, dropped)
        if guidance not in (0.0, 1.0):  # both predictions in one pass of a doubled batch
            doubled = [torch.cat([b, b]) for b in bias]
            both = torch.cat([conditional, unconditional])
            seed2, mask2, valid2 = (torch.cat([v, v]) for v in (seed, seed_mask, valid))

        def velocity(x: Tensor, t: float) -> Tensor:
            # Guidance mixes the predictions; the velocity is linear in them, so either way.
            if guidance in (0.0, 1.0):
                condition = conditional if guidance == 1.0 else unconditional
                times = x.new_full((batch,), t)
                prediction = net(x, times, condition, seed, seed_mask, valid, bias)
            else:
                times = x.new_full((2 * batch,), t)
                pair = net(torch.cat([x, x]), times, both, seed2, mask2, valid2, doubled)
                cond, uncond = pair.chunk(2)
                prediction = uncond + guidance * (cond - uncond)
            return self.velocity_of(prediction, x, t)

        x = noise
        for i in range(steps):
            x = solver.step(velocity, x, i / steps, 1.0 / steps)
        return x * valid[..., None].to(x.dtype)


@NETWORKS.register("flow_velocity")
class VelocityFlowGesture(FlowGesture):
    """The flow family in its textbook form: the network predicts the velocity ``x1 - x0``.

    Trained by ``flow_matching`` (the velocity's MSE); its motion estimate for motion-space
    terms is ``x_t + (1 - t) v``. Same arguments as :class:`FlowGesture`. Its final solver
    step adds what is left of the noise the velocity failed to cancel, so its motion is rougher
    than :class:`FlowGesture`'s at the same training budget (``benchmarks/RESULTS.md``).
    """

    def default_loss(self, root_channels: int) -> WeightedSum:
        """The flow-matching loss (the velocity's MSE)."""
        from cospeech.losses import WeightedSum
        from cospeech.models.flow.loss import FlowMatchingLoss

        return WeightedSum({"flow_matching": FlowMatchingLoss()})

    def training_output(  # noqa: D102
        self, prediction: Tensor, x: Tensor, t: Tensor, noise: Tensor, targets: Tensor
    ) -> FlowOutput:
        estimate = x + (1 - t)[:, None, None] * prediction
        return FlowOutput(estimate, estimate, None, prediction, targets - noise)

    def velocity_of(self, prediction: Tensor, x: Tensor, t: float) -> Tensor:  # noqa: D102
        return prediction


def _noise(like: Tensor, lengths: Tensor, generators: list[torch.Generator] | None) -> Tensor:
    """Unit Gaussian noise shaped ``like``: each clip's valid frames from its own generator."""
    if generators is None:
        return torch.randn_like(like)
    noise = torch.zeros_like(like)
    for item, (frames, generator) in enumerate(zip(lengths.tolist(), generators, strict=True)):
        if frames > 0:
            shape = (frames, like.shape[-1])
            noise[item, :frames] = torch.randn(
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


def _smootherstep(frames: int, like: Tensor) -> Tensor:
    """``frames`` weights rising from 0 to 1, flat at both ends: a cross-fade adds no jerk."""
    u = torch.arange(1, frames + 1, device=like.device, dtype=like.dtype) / (frames + 1)
    return u**3 * (u * (6 * u - 15) + 10)
