"""The model protocol: what training, generation and checkpoints ask of every network family.

A family is a subclass of :class:`GestureNetwork` registered in ``NETWORKS`` and picked by
``class_path`` like any part (``tacotron2``, ``flow``). Training calls :meth:`~GestureNetwork.
forward` (one differentiable pass over a padded batch, targets known) and takes the family's
:meth:`~GestureNetwork.default_loss`; generation calls :meth:`~GestureNetwork.generate` with
the options the family names in ``generation_options``, reusing what
:meth:`~GestureNetwork.generation_cache` builds per batch size; a checkpoint stores the
network's spec (its ``class_path`` and arguments, :func:`~cospeech.parts.part_spec`) and its
``state_dict``, nothing else of it.
"""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import torch
from torch import Tensor, nn

from cospeech.config import instantiate, to_container
from cospeech.errors import ConfigError, GenerationError, GenerationOptionError
from cospeech.nn.output import GestureOutput
from cospeech.parts import Part
from cospeech.registry import Registry

if TYPE_CHECKING:
    from cospeech.losses import WeightedSum

__all__ = [
    "NETWORKS",
    "GenerationOption",
    "GestureNetwork",
    "NetworkStream",
    "OnnxGraph",
    "OnnxGraphs",
    "build_network",
    "data_size",
]


@dataclass(frozen=True)
class GenerationOption:
    """One keyword argument of a family's :meth:`~GestureNetwork.generate`, as users give it.

    ``cospeech generate`` and ``cospeech stream`` offer every registered family's options as
    flags (``--name``; underscores as hyphens), parsed by ``parse`` and checked by the
    family's :meth:`~GestureNetwork.check_generation_options`; ``Generator(options=...)``
    takes them by name.

    Args:
        name: The keyword of :meth:`~GestureNetwork.generate`.
        parse: Turns the command line's text into the value (``int``, ``float``, a checked
            type such as :func:`cospeech.options.count`); it raises ``ValueError`` or
            ``argparse.ArgumentTypeError`` for a bad one.
        help: One line for ``--help``.
        command_line: False for an option only Python gives (another flag sets it).
    """

    name: str
    parse: Callable[[str], Any] = str
    help: str = ""
    command_line: bool = True

    @property
    def flag(self) -> str:
        """The command-line flag: ``--name`` with underscores as hyphens."""
        return "--" + self.name.replace("_", "-")


class OnnxGraph(NamedTuple):
    """One module as ``cospeech export --format onnx`` writes it.

    Attributes:
        module: The module exported (its ``forward`` takes ``args``).
        args: Example inputs, batch one.
        inputs: The graph's input names, one per ``args``.
        outputs: Its output names.
        free_time: Whether every input's (and output's) axis 1 is free (frames); otherwise the
            shapes are the examples'.
    """

    module: nn.Module
    args: tuple[Tensor, ...]
    inputs: list[str]
    outputs: list[str]
    free_time: bool


class OnnxGraphs(NamedTuple):
    """A family's exported form: the graphs by file name and what their runtime must know."""

    graphs: dict[str, OnnxGraph]
    meta: dict[str, Any]


def data_size(name: str, value: int | None) -> int:
    """A network's ``in_dim`` or ``out_dim``, which a recipe may leave to the data (null).

    ``cospeech fit`` fills a null size from the data (the features' columns, the
    representation's channels) before it builds the network; anything else needs a number.

    Raises:
        ConfigError: If ``value`` is None.
    """
    if value is None:
        raise ConfigError(
            f"model.network.{name} is null: `cospeech fit` takes it from the data (the "
            "features' columns, the motion representation's channels); a network built by "
            "itself needs a number"
        )
    return value


class NetworkStream(ABC):
    """One stream of a network: feature frames in as they come, poses out as they are decided.

    Made by :meth:`GestureNetwork.stream`; the poses are what :meth:`GestureNetwork.generate`
    gives for the whole clip, to rounding.
    """

    #: Feature frames past pose ``t`` that deciding it waits for.
    lookahead_frames: int = 0

    @abstractmethod
    def push(self, features: Tensor) -> Tensor:
        """``(n, in_dim)`` new normalised feature frames -> ``(m, out_dim)`` newly decided poses."""

    @abstractmethod
    def finish(self) -> Tensor:
        """The poses left once the clip has ended, ``(m, out_dim)``."""


class GestureNetwork(Part, nn.Module, ABC):
    """A network family: speech features ``(B, T, in_dim)`` in, motion ``(B, T, out_dim)`` out.

    One output frame per input frame. Subclasses set ``in_dim`` and ``out_dim`` and implement
    :meth:`forward`, :meth:`generate` and :meth:`default_loss`.
    """

    in_dim: int
    out_dim: int
    #: The keyword arguments of :meth:`generate` beyond the common ones that generation may
    #: set, declared (``cospeech generate`` flags, ``Generator(options=...)``).
    generation_option_specs: ClassVar[tuple[GenerationOption, ...]] = ()
    #: Further options by name only (a command-line type from the default's: int, float,
    #: else text), for a family that needs no more.
    generation_option_names: ClassVar[tuple[str, ...]] = ()

    @abstractmethod
    def forward(
        self,
        inputs: Tensor,
        lengths: Tensor,
        targets: Tensor,
        teacher_forcing: float = 1.0,
        generator: torch.Generator | None = None,
    ) -> GestureOutput:
        """The training pass, differentiable, on a padded batch.

        Args:
            inputs: ``(B, T, in_dim)`` features.
            lengths: ``(B,)`` valid frames.
            targets: ``(B, T, out_dim)`` motion, in the space the network predicts.
            teacher_forcing: Probability of feeding target frames back (autoregressive
                families; others refuse anything but 1).
            generator: Random source of the pass (default: torch's global one).
        """

    @abstractmethod
    def generate(
        self,
        inputs: Tensor,
        lengths: Tensor | None = None,
        *,
        seed: int | None = None,
        keep_alignments: bool = True,
        cache: Any = None,
        **options: Any,
    ) -> GestureOutput:
        """Motion for a padded batch, without targets.

        Args:
            inputs: ``(B, T, in_dim)`` features.
            lengths: ``(B,)`` valid frames (default: all ``T``).
            seed: Seed of the generation's random draws, for reproducible output.
            keep_alignments: Return attention weights where the family has them.
            cache: What :meth:`generation_cache` built for this batch size, or None.
            **options: The family's own, named in ``generation_option_names``.
        """

    @abstractmethod
    def default_loss(self, root_channels: int) -> WeightedSum:
        """The training loss when the recipe names none.

        Args:
            root_channels: Root translation channels at the end of the motion (3 full body,
                0 upper body).
        """

    def generation_cache(self, batch_size: int) -> Any:
        """Built once per batch size and passed to every :meth:`generate` call (default: none).

        Valid while the weights do not change.
        """
        return None

    def stream(self, **options: Any) -> NetworkStream:
        """A stream of this network (its state carried from chunk to chunk).

        Args:
            **options: Generation options, as :meth:`generate`'s.

        Raises:
            GenerationError: The family needs the whole clip (the default).
        """
        raise GenerationError(
            f"the {self.family()} family cannot stream: it needs the whole clip before its "
            "first pose; the realtime recipe's network (tacotron2_streaming) streams"
        )

    def quantized(self, mode: str) -> GestureNetwork:
        """This network with quantised layers for faster CPU generation (``"int8"``).

        Raises:
            GenerationOptionError: The family has no quantised execution (option ``quantize``).
        """
        raise GenerationOptionError(
            f"quantize: the {self.family()} family has no quantised form ({mode!r})", "quantize"
        )

    def onnx_graphs(self) -> OnnxGraphs:
        """This network as ONNX-exportable modules, for ``cospeech export --format onnx``.

        Raises:
            GenerationError: The family is not exported (the default).
        """
        raise GenerationError(
            f"export: the {self.family()} network is not exported; ONNX export takes the "
            "Tacotron2 family with a locality-constrained attention (the preset, realtime)"
        )

    @classmethod
    def family(cls) -> str:
        """The family's registered name (the class name where it has none)."""
        return NETWORKS.alias_of(cls) or cls.__name__

    @classmethod
    def declared_generation_options(cls) -> tuple[GenerationOption, ...]:
        """Every generation option, declared or named (:attr:`generation_option_specs` first)."""
        declared = list(cls.generation_option_specs)
        known = {o.name for o in declared}
        defaults = cls.generation_options()
        for name in cls.generation_option_names:
            if name not in known:
                default = defaults[name]
                parse = type(default) if type(default) in (int, float) else str
                declared.append(GenerationOption(name, parse))
                known.add(name)
        return tuple(declared)

    @classmethod
    def generation_options(cls) -> dict[str, Any]:
        """The generation options and their defaults, from :meth:`generate`'s signature.

        Raises:
            TypeError: An option is declared that :meth:`generate` has no keyword for.
        """
        parameters = inspect.signature(cls.generate).parameters
        names = [o.name for o in cls.generation_option_specs]
        names += [n for n in cls.generation_option_names if n not in names]
        missing = [n for n in names if n not in parameters]
        if missing:
            raise TypeError(
                f"{cls.__name__}: generation option(s) {missing} are not keywords of its generate()"
            )
        return {name: parameters[name].default for name in names}

    def check_generation_options(self, options: Mapping[str, Any]) -> dict[str, Any]:
        """``options`` if :meth:`generate` takes them all (a family may check values too).

        Raises:
            GenerationOptionError: Naming the first it does not take, and those it does.
        """
        known = self.generation_options()
        for name in options:
            if name not in known:
                takes = ", ".join(known) or "none"
                raise GenerationOptionError(
                    f"generation option {name!r}: the {self.family()} family does not take it "
                    f"(its options: {takes})",
                    name,
                )
        return dict(options)


NETWORKS: Registry[GestureNetwork] = Registry("network", GestureNetwork)


def build_network(spec: Any, field: str = "network") -> GestureNetwork:
    """The network of a ``{class_path, init_args}`` spec (None: the preset's Tacotron2).

    A mapping without ``class_path`` is taken as the arguments of the Tacotron2 network (what
    checkpoints written before the network was a typed part hold).

    Raises:
        ConfigError: Naming ``field`` if the spec is malformed or the class rejects it.
    """
    spec = to_container(spec)
    if spec is None:
        spec = {"class_path": "tacotron2"}
    elif isinstance(spec, dict) and "class_path" not in spec:
        spec = {"class_path": "tacotron2", "init_args": spec}
    return instantiate(spec, NETWORKS, field=field)
