"""The flow family's network: a conv + transformer over motion frames (pure torch).

Every frame attends to the frames within ``radius`` of it, with a learned bias per head and
offset and no absolute positions, so the network is the same at every place of a clip: trained
on clips of any length, it runs on a clip of any other length in one pass. The attention is
computed block by block (each block of ``radius`` queries against the three blocks around it),
so its cost grows with the clip's length, not its square.
"""

from __future__ import annotations

import math
from typing import cast

import torch
import torch.nn.functional as F
from torch import Tensor, nn

__all__ = ["FlowTransformer", "LocalSelfAttention", "time_embedding"]

# A large finite value rather than -inf: a query whose keys are all padding (past a clip's
# end) then gets a uniform softmax, not NaN; its output is masked away anyway.
_MASKED = -1e9


def time_embedding(t: Tensor, dim: int) -> Tensor:
    """Sinusoidal embedding of flow times ``t``: ``(B,)`` in [0, 1] -> ``(B, dim)``."""
    half = dim // 2
    frequencies = torch.exp(
        -math.log(10_000.0) * torch.arange(half, device=t.device, dtype=torch.float32) / half
    )
    angles = 1000.0 * t.float()[:, None] * frequencies[None]
    embedding = torch.cat([angles.sin(), angles.cos()], dim=-1)
    return F.pad(embedding, (0, dim - 2 * half))


class LocalSelfAttention(nn.Module):
    """Multi-head self-attention of each frame over the frames within ``radius`` of it.

    Args:
        dim: Model width.
        heads: Attention heads (``dim`` divisible by it).
        radius: Frames either side a frame attends to.
        dropout: Dropout on the attention weights (training only).
    """

    def __init__(self, dim: int, heads: int, radius: int, dropout: float = 0.0) -> None:
        super().__init__()
        if dim % heads:
            raise ValueError(f"dim {dim} is not divisible by heads {heads}")
        self.heads, self.radius, self.dropout = heads, radius, dropout
        self.qkv = nn.Linear(dim, 3 * dim)
        self.out = nn.Linear(dim, dim)
        # One learned bias per head and offset -radius..radius: the only position signal.
        self.offset_bias = nn.Parameter(torch.zeros(heads, 2 * radius + 1))

    def block_bias(self, valid: Tensor) -> Tensor:
        """The additive attention mask of every block: ``(B, H, n_blocks, R, 3R)``.

        Computed once per clip batch and reused by every step of the sampler.

        Args:
            valid: ``(B, T)`` True on a clip's frames.
        """
        r = self.radius
        frames = valid.shape[1]
        blocks = -(-frames // r)
        query = torch.arange(r, device=valid.device)[:, None]
        key = torch.arange(3 * r, device=valid.device)[None, :]
        offset = key - r - query  # key frame minus query frame, (R, 3R)
        inside = offset.abs() <= r
        bias = self.offset_bias[:, (offset.clamp(-r, r) + r)]  # (H, R, 3R)
        bias = bias.masked_fill(~inside, _MASKED)
        keys = F.pad(valid, (r, blocks * r - frames + r), value=False)
        key_valid = keys.unfold(1, 3 * r, r)  # (B, n_blocks, 3R)
        return bias[None, :, None] + torch.where(key_valid, 0.0, _MASKED)[:, None, :, None]

    def forward(self, x: Tensor, bias: Tensor) -> Tensor:
        """``(B, T, dim)`` frames and :meth:`block_bias` -> ``(B, T, dim)``."""
        batch, frames, dim = x.shape
        r, heads = self.radius, self.heads
        blocks = bias.shape[2]
        q, k, v = self.qkv(x).view(batch, frames, 3, heads, dim // heads).unbind(2)
        pad = blocks * r - frames
        q = F.pad(q, (0, 0, 0, 0, 0, pad)).view(batch, blocks, r, heads, -1)
        k = F.pad(k, (0, 0, 0, 0, r, pad + r)).unfold(1, 3 * r, r)  # (B, nb, H, dh, 3R)
        v = F.pad(v, (0, 0, 0, 0, r, pad + r)).unfold(1, 3 * r, r)
        attended = F.scaled_dot_product_attention(
            q.permute(0, 3, 1, 2, 4),  # (B, H, nb, R, dh)
            k.permute(0, 2, 1, 4, 3),  # (B, H, nb, 3R, dh)
            v.permute(0, 2, 1, 4, 3),
            attn_mask=bias.to(q.dtype),
            dropout_p=self.dropout if self.training else 0.0,
        )
        attended = attended.permute(0, 2, 3, 1, 4).reshape(batch, blocks * r, dim)
        return self.out(attended[:, :frames])


class _Block(nn.Module):
    """Pre-norm transformer block: local self-attention, then a feed-forward layer."""

    def __init__(self, dim: int, heads: int, radius: int, ff_dim: int, dropout: float) -> None:
        super().__init__()
        self.norm1 = nn.LayerNorm(dim)
        self.attention = LocalSelfAttention(dim, heads, radius, dropout)
        self.norm2 = nn.LayerNorm(dim)
        self.ff = nn.Sequential(
            nn.Linear(dim, ff_dim), nn.GELU(), nn.Dropout(dropout), nn.Linear(ff_dim, dim)
        )
        self.drop = nn.Dropout(dropout)

    def forward(self, x: Tensor, bias: Tensor) -> Tensor:
        x = x + self.drop(self.attention(self.norm1(x), bias))
        return x + self.drop(self.ff(self.norm2(x)))


class FlowTransformer(nn.Module):
    """``f(x_t, t | speech, seed poses)``: what a flow network predicts at ``x_t`` (per frame).

    :class:`~cospeech.models.flow.FlowGesture` reads it as the clean motion,
    :class:`~cospeech.models.flow.VelocityFlowGesture` as the velocity.

    The frame's noisy motion, its seed pose (where one is given: the frames a window continues)
    and the seed mask are projected and added to the frame's projected speech features (or a
    learned null condition, for classifier-free guidance) and the flow time's embedding; a
    depthwise convolution and local-attention blocks follow.

    Args:
        in_dim: Speech feature channels per frame.
        out_dim: Motion channels.
        dim: Model width.
        layers: Transformer blocks.
        heads: Attention heads.
        radius: Frames either side a frame attends to, per block.
        ff_dim: Feed-forward width.
        conv_kernel: Width of the depthwise convolution over frames (odd).
        dropout: Dropout in the blocks and on the speech condition.
    """

    def __init__(
        self,
        in_dim: int,
        out_dim: int,
        dim: int = 256,
        layers: int = 6,
        heads: int = 4,
        radius: int = 32,
        ff_dim: int = 1024,
        conv_kernel: int = 5,
        dropout: float = 0.1,
    ) -> None:
        super().__init__()
        if conv_kernel % 2 == 0:
            raise ValueError(f"conv_kernel must be odd, got {conv_kernel}")
        self.dim = dim
        self.condition = nn.Sequential(nn.Linear(in_dim, dim), nn.GELU(), nn.Linear(dim, dim))
        self.null_condition = nn.Parameter(torch.zeros(dim))
        self.condition_drop = nn.Dropout(dropout)
        self.motion = nn.Linear(2 * out_dim + 1, dim)
        self.time = nn.Sequential(nn.Linear(dim, dim), nn.SiLU(), nn.Linear(dim, dim))
        self.conv = nn.Conv1d(dim, dim, conv_kernel, padding=conv_kernel // 2, groups=dim)
        self.blocks = nn.ModuleList(
            _Block(dim, heads, radius, ff_dim, dropout) for _ in range(layers)
        )
        self.norm = nn.LayerNorm(dim)
        self.head = nn.Linear(dim, out_dim)
        nn.init.zeros_(self.head.weight)  # starts at zero: the mean pose (z-scored motion)
        nn.init.zeros_(self.head.bias)

    def bias(self, valid: Tensor) -> list[Tensor]:
        """Each block's attention mask for clips with ``valid`` ``(B, T)`` frames."""
        return [cast(_Block, block).attention.block_bias(valid) for block in self.blocks]

    def encode_condition(self, features: Tensor, drop: Tensor | None = None) -> Tensor:
        """``(B, T, in_dim)`` speech features -> ``(B, T, dim)``; rows of ``drop`` get the null.

        Independent of the flow time, so the sampler computes it once per clip.

        Args:
            features: The frames' input features.
            drop: ``(B,)`` True where the condition is dropped (the unconditional prediction).
        """
        condition = self.condition_drop(self.condition(features))
        if drop is not None:
            condition = torch.where(drop[:, None, None], self.null_condition, condition)
        return condition

    def forward(
        self,
        x: Tensor,
        t: Tensor,
        condition: Tensor,
        seed: Tensor,
        seed_mask: Tensor,
        valid: Tensor,
        bias: list[Tensor],
    ) -> Tensor:
        """The prediction at ``x``.

        Args:
            x: ``(B, T, out_dim)`` motion at flow time ``t``.
            t: ``(B,)`` flow times (0: noise, 1: motion).
            condition: ``(B, T, dim)`` from :meth:`encode_condition`.
            seed: ``(B, T, out_dim)`` seed poses (zero where there are none).
            seed_mask: ``(B, T, 1)`` 1 on seed frames.
            valid: ``(B, T)`` True on the clips' frames.
            bias: From :meth:`bias`.

        Returns:
            ``(B, T, out_dim)``, zero past each clip's end.
        """
        keep = valid[..., None].to(x.dtype)
        h = self.motion(torch.cat([x, seed * seed_mask, seed_mask], dim=-1)) + condition
        h = (h + self.time(time_embedding(t, self.dim).to(h.dtype))[:, None]) * keep
        h = h + self.conv(h.transpose(1, 2)).transpose(1, 2) * keep
        for block, block_bias in zip(self.blocks, bias, strict=True):
            h = block(h, block_bias)
        return self.head(self.norm(h)) * keep
