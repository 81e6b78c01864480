"""``Tacotron2Gesture``: speech features in, motion out (pure torch; no Lightning)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import torch
from torch import Tensor

from cospeech.config import instantiate
from cospeech.errors import ConfigError, GenerationError
from cospeech.execution.fused import InferenceCell
from cospeech.models.base import (
    NETWORKS,
    GenerationOption,
    GestureNetwork,
    NetworkStream,
    OnnxGraphs,
    data_size,
)
from cospeech.models.tacotron2.attention import ATTENTIONS, Attention, LocalityConstrainedAttention
from cospeech.models.tacotron2.layers import Decoder, Encoder, Postnet
from cospeech.nn.masks import length_mask
from cospeech.nn.output import GestureOutput
from cospeech.options import check_range
from cospeech.parts import part_spec

if TYPE_CHECKING:
    from cospeech.losses import WeightedSum

__all__ = ["Tacotron2Gesture"]


@NETWORKS.register("tacotron2")
class Tacotron2Gesture(GestureNetwork):
    """The seed's Tacotron2 gesture model with a swappable attention.

    Args:
        in_dim: Input features (427); null in a recipe: the features' (see
            :func:`~cospeech.models.data_size`).
        out_dim: Motion channels (78 full body, 57 upper body); null in a recipe: the
            representation's on the data's skeleton.
        encoder_dim: Encoder width (512).
        encoder_convolutions: Encoder convolutions (3).
        encoder_kernel: Their width (5).
        prenet_dim: Decoder prenet width (256).
        attention_rnn_dim: Attention LSTMCell (1024).
        decoder_rnn_dim: Decoder LSTMCell (1024).
        attention: An :class:`Attention`; a factory called with ``(query_dim, memory_dim)``
            (what LightningCLI makes of a ``{class_path, init_args}`` entry); or such a spec,
            whose ``query_dim``/``memory_dim`` are filled in. Default the preset's
            locality-constrained attention (128, 32 filters, kernel 31, W = 30).
        postnet_channels: Postnet width (512).
        postnet_convolutions: Postnet layers (5).
        postnet_kernel: Their width (5).
        p_attention_dropout: Attention cell dropout (0.1).
        p_decoder_dropout: Decoder cell dropout (0.1).
        inference_prenet_dropout: Keep the prenets' dropout when not training, as the seed does
            (True); False makes generation deterministic.
    """

    @classmethod
    def example_args(cls) -> dict[str, Any]:  # noqa: D102
        return {
            "encoder_dim": 16, "prenet_dim": 8, "attention_rnn_dim": 16, "decoder_rnn_dim": 16,
            "postnet_channels": 8, "inference_prenet_dropout": False,
        }  # fmt: skip

    generation_option_specs = (
        # The command line's --no-dropout (Generator's prenet_dropout=False) sets it.
        GenerationOption("prenet_dropout", command_line=False),
    )
    # Subclasses swap these (see reference.py here for the seed's padded-batch behaviour).
    encoder_class: type[Encoder] = Encoder
    decoder_class: type[Decoder] = Decoder
    postnet_class: type[Postnet] = Postnet

    def __init__(
        self,
        in_dim: int | None = 427,
        out_dim: int | None = 78,
        encoder_dim: int = 512,
        encoder_convolutions: int = 3,
        encoder_kernel: int = 5,
        prenet_dim: int = 256,
        attention_rnn_dim: int = 1024,
        decoder_rnn_dim: int = 1024,
        # Typed as LightningCLI's factory alone (it reads the default's arguments from this
        # lambda); an Attention, a spec or None are taken too, as the docstring says.
        attention: Callable[[int, int], Attention] = (
            lambda query_dim, memory_dim: LocalityConstrainedAttention(
                query_dim, memory_dim, attention_dim=128, n_filters=32, kernel_size=31, window=30
            )
        ),
        postnet_channels: int = 512,
        postnet_convolutions: int = 5,
        postnet_kernel: int = 5,
        p_attention_dropout: float = 0.1,
        p_decoder_dropout: float = 0.1,
        inference_prenet_dropout: bool = True,
    ) -> None:
        super().__init__()
        in_dim, out_dim = data_size("in_dim", in_dim), data_size("out_dim", out_dim)
        sizes = {
            "in_dim": in_dim, "out_dim": out_dim, "encoder_dim": encoder_dim,
            "encoder_convolutions": encoder_convolutions, "encoder_kernel": encoder_kernel,
            "prenet_dim": prenet_dim, "attention_rnn_dim": attention_rnn_dim,
            "decoder_rnn_dim": decoder_rnn_dim, "postnet_channels": postnet_channels,
            "postnet_convolutions": postnet_convolutions, "postnet_kernel": postnet_kernel,
        }  # fmt: skip
        for name, value in sizes.items():  # else torch's own error, deep in the first step
            check_range(f"model.network.{name}", value, 1, 1_000_000, whole=True)
        check_range("model.network.p_attention_dropout", p_attention_dropout, 0, 1)
        check_range("model.network.p_decoder_dropout", p_decoder_dropout, 0, 1)
        given: Any = attention
        if given is None:
            built: Attention = LocalityConstrainedAttention(attention_rnn_dim, encoder_dim)
        elif isinstance(given, Attention):
            built = given
        elif isinstance(given, dict | str) or not callable(given):
            built = instantiate(
                given, ATTENTIONS, field="attention", query_dim=attention_rnn_dim,
                memory_dim=encoder_dim,
            )  # fmt: skip
        else:  # a factory, as LightningCLI gives it
            built = given(attention_rnn_dim, encoder_dim)
            if not isinstance(built, Attention):
                raise ConfigError(
                    f"attention: the factory gave a {type(built).__name__}, not an Attention"
                )
        # Recorded as the spec of what was built: its two sizes are this network's to give.
        self.record_argument("attention", part_spec(built, skip=("query_dim", "memory_dim")))
        self.encoder = self.make_encoder(in_dim, encoder_dim, encoder_convolutions, encoder_kernel)
        self.decoder = self.decoder_class(
            out_dim,
            encoder_dim,
            built,
            prenet_dim,
            attention_rnn_dim,
            decoder_rnn_dim,
            p_attention_dropout,
            p_decoder_dropout,
        )
        self.postnet = self.make_postnet(
            out_dim, postnet_channels, postnet_convolutions, postnet_kernel
        )
        self.inference_prenet_dropout = inference_prenet_dropout
        self.in_dim, self.out_dim = in_dim, out_dim

    def make_encoder(self, in_dim: int, dim: int, n_convolutions: int, kernel_size: int) -> Encoder:
        """The encoder (``encoder_class``'s); a subclass may build it with more arguments."""
        return self.encoder_class(in_dim, dim, n_convolutions, kernel_size)

    def make_postnet(
        self, dim: int, channels: int, n_convolutions: int, kernel_size: int
    ) -> Postnet:
        """The postnet (``postnet_class``'s); a subclass may build it with more arguments."""
        return self.postnet_class(dim, channels, n_convolutions, kernel_size)

    def default_loss(self, root_channels: int) -> WeightedSum:
        """The paper's loss (eqs. 6-8): see :func:`~cospeech.losses.preset_loss`."""
        from cospeech.losses import preset_loss

        return preset_loss(root_channels)

    def generation_cache(self, batch_size: int) -> tuple[InferenceCell, InferenceCell] | None:
        """The decoder's inference cells for this batch size (copies of the cells' weights)."""
        return self.decoder.inference_cells(batch_size)

    def stream(self, **options: Any) -> NetworkStream:
        """Refused: the encoder's BiLSTM reads the whole clip before the first pose."""
        raise GenerationError(
            f"the {self.family()} network cannot stream: its encoder is a bidirectional LSTM "
            "over the whole clip and its attention reads "
            f"{getattr(self.decoder.attention, 'ahead', 'any number of')} frames ahead; train "
            "a streaming network (cospeech fit --config realtime: tacotron2_streaming)"
        )

    def onnx_graphs(self) -> OnnxGraphs:
        """The encoder, one decoder step and the postnet (:mod:`~.onnx_graphs`)."""
        from cospeech.models.tacotron2.onnx_graphs import onnx_graphs

        return onnx_graphs(self)

    def quantized(self, mode: str) -> Tacotron2Gesture:
        """A copy with int8 dynamically quantised decoder layers and cells (CPU)."""
        from cospeech.execution.quantize import quantize

        return quantize(self, mode)

    def _run(
        self,
        inputs: Tensor,
        lengths: Tensor,
        targets: Tensor | None,
        prenet_dropout: bool,
        teacher_forcing: float,
        generator: torch.Generator | None,
        keep_alignments: bool,
        cells: tuple[InferenceCell, InferenceCell] | None = None,
    ) -> GestureOutput:
        memory = self.encoder(inputs, lengths, prenet_dropout, generator)
        decoded, alignments = self.decoder(
            memory,
            lengths,
            targets,
            prenet_dropout,
            teacher_forcing,
            generator,
            keep_alignments,
            cells,
        )
        valid = length_mask(lengths, inputs.shape[1])[..., None]
        refined = self.refine(decoded, lengths, valid)
        return GestureOutput(decoded * valid, refined * valid, alignments)

    def refine(self, decoded: Tensor, lengths: Tensor, valid: Tensor) -> Tensor:
        """Decoder output plus the postnet's correction, ``(B, T, out_dim)``.

        The frames past each length are zeroed before the postnet, so a batched item equals
        the item alone (``valid``: ``(B, T, 1)``); the caller zeroes them in the result.
        """
        decoded = decoded * valid
        return decoded + self.postnet(decoded, lengths)

    def forward(
        self,
        inputs: Tensor,
        lengths: Tensor,
        targets: Tensor,
        teacher_forcing: float = 1.0,
        generator: torch.Generator | None = None,
    ) -> GestureOutput:
        """Teacher-forced pass (training).

        Args:
            inputs: ``(B, T, in_dim)`` features.
            lengths: ``(B,)`` valid frames.
            targets: ``(B, T, out_dim)`` motion.
            teacher_forcing: Probability of feeding the target frame (1: always).
            generator: Random source for dropout and scheduled sampling.
        """
        dropout = self.training or self.inference_prenet_dropout
        return self._run(inputs, lengths, targets, dropout, teacher_forcing, generator, True)

    @torch.no_grad()
    def generate(
        self,
        inputs: Tensor,
        lengths: Tensor | None = None,
        prenet_dropout: bool | None = None,
        seed: int | None = None,
        keep_alignments: bool = True,
        cells: tuple[InferenceCell, InferenceCell] | None = None,
        cache: tuple[InferenceCell, InferenceCell] | None = None,
        **options: Any,
    ) -> GestureOutput:
        """Free-running generation for a padded batch, one output frame per input frame.

        Args:
            inputs: ``(B, T, in_dim)`` features.
            lengths: ``(B,)`` valid frames (default: all ``T``).
            prenet_dropout: None for the model's default (the seed's: on); False for
                deterministic output.
            seed: Seed of the prenet dropout, for reproducible output.
            keep_alignments: Return the attention weights (``(B, T, T)``; turn off for very
                long clips).
            cells: The decoder's cells from ``decoder.inference_cells(B)``, built once for
                many calls (default: built for this one; see
                :meth:`~cospeech.models.tacotron2.layers.Decoder.forward`).
            cache: The same, as :meth:`generation_cache` gives it (the protocol's name).
            **options: None: this family's only option is ``prenet_dropout``.
        """
        self.check_generation_options(options)
        cells = cache if cells is None else cells
        if lengths is None:
            lengths = torch.full(
                (inputs.shape[0],), inputs.shape[1], dtype=torch.long, device=inputs.device
            )
        dropout = self.inference_prenet_dropout if prenet_dropout is None else prenet_dropout
        generator = None
        if seed is not None:
            generator = torch.Generator(device=inputs.device).manual_seed(seed)
        return self._run(inputs, lengths, None, dropout, 1.0, generator, keep_alignments, cells)
