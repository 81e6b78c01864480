"""What generation is asked for: a clip's files (or a loaded clip), and a dataset split's clips."""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from pathlib import Path

from cospeech.data.clip import Clip
from cospeech.data.genea2023 import DyadicEntry, open_dataset

__all__ = ["GenerationInput", "Path_", "dataset_inputs"]

Path_ = str | PathLike[str]


@dataclass(frozen=True)
class GenerationInput:
    """One clip to generate for: its audio, optional transcript and speaker, and a name.

    Args:
        wav: The speech (a file or a loaded clip).
        tsv: Its transcript.
        speaker: Zero-based speaker index.
        name: Output name (default: the file stem).
        interlocutor: In a dyadic recording, the other party's input (its ``bvh`` is read), for
            models with interlocutor features.
        bvh: The party's motion: read for an interlocutor only.
    """

    wav: Path_ | Clip
    tsv: Path_ | None = None
    speaker: int | None = None
    name: str | None = None
    interlocutor: GenerationInput | None = None
    bvh: Path_ | None = None

    @property
    def label(self) -> str:
        """The clip's name (the file stem by default)."""
        if self.name is not None:
            return self.name
        return self.wav.name if isinstance(self.wav, Clip) else Path(self.wav).stem


def dataset_inputs(root: Path_, split: str) -> tuple[list[GenerationInput], list[str]]:
    """The clips of a dataset split as inputs (speakers from its metadata).

    Any layout :func:`~cospeech.data.genea2023.open_dataset` reads: GENEA 2022, GENEA 2023 (each
    input carries its interlocutor's, with its motion) or a plain folder.

    Returns:
        The inputs, and the problems the dataset reader found (missing files and such).
    """
    entries, problems = open_dataset(root).entries(split)
    items = []
    for e in entries:
        interlocutor = None
        if isinstance(e, DyadicEntry):
            other = e.interlocutor
            interlocutor = GenerationInput(other.wav, other.tsv, other.speaker, bvh=other.bvh)
        items.append(GenerationInput(e.wav, e.tsv, e.speaker, e.name, interlocutor))
    return items, problems
