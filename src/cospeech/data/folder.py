"""A plain folder of recordings: ``name.wav`` + ``name.bvh`` [+ ``name.tsv``], no metadata.

Either the files sit in the root itself (one split, ``trn``) or in split folders beneath it
(``<root>/trn/a.wav``, ``<root>/val/b.wav``, ...). There is no metadata, so every clip is
speaker 0 and has no finger flag; for several speakers use the GENEA layout's metadata file.
A clip's motion and transcript are the files with its stem beside its audio: a clip without
motion is left out of a split that has motion for others (reported), and a missing transcript
is only what it is.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

from cospeech.data.genea2022 import ClipEntry, metadata_path
from cospeech.errors import MetadataError

__all__ = ["ROOT_SPLIT", "FolderDataset"]

#: The split of a folder whose recordings sit in the root itself.
ROOT_SPLIT = "trn"


class FolderDataset:
    """Recordings as plain files in a folder (or its split folders).

    Args:
        root: The folder.
        n_speakers: Accepted for the same call as the GENEA layouts (every clip is speaker 0).
    """

    def __init__(self, root: str | PathLike[str], n_speakers: int | None = None) -> None:
        self.root = Path(root)
        if not self.root.is_dir():
            raise MetadataError("dataset root is not a folder", self.root)

    @staticmethod
    def is_layout(root: str | PathLike[str]) -> bool:
        """Whether ``root`` holds ``.wav`` files itself or in split folders without metadata."""
        root = Path(root)
        if not root.is_dir():
            return False
        if any(root.glob("*.wav")):
            return True
        return any(
            p.is_dir() and any(p.glob("*.wav")) and metadata_path(root, p.name) is None
            for p in root.iterdir()
        )

    def _folder(self, split: str) -> Path:
        return self.root if any(self.root.glob("*.wav")) else self.root / split

    def splits(self) -> list[str]:
        """``["trn"]`` for a root of recordings, else the split folders that hold ``.wav``."""
        if any(self.root.glob("*.wav")):
            return [ROOT_SPLIT]
        return sorted(p.name for p in self.root.iterdir() if p.is_dir() and any(p.glob("*.wav")))

    def entries(self, split: str) -> tuple[list[ClipEntry], list[str]]:
        """The split's clips, and a line for each one left out (audio without its motion)."""
        if split not in self.splits():
            raise MetadataError(f"no split {split!r} (this folder has {self.splits()})", self.root)
        folder = self._folder(split)
        wavs = sorted(folder.glob("*.wav"))
        has_motion = any(folder.glob("*.bvh"))
        entries, problems = [], []
        for wav in wavs:
            bvh, tsv = wav.with_suffix(".bvh"), wav.with_suffix(".tsv")
            if has_motion and not bvh.is_file():
                problems.append(f"{split}/{wav.stem}: missing {bvh}")
                continue
            entries.append(
                ClipEntry(
                    name=wav.stem,
                    split=split,
                    wav=wav,
                    tsv=tsv if tsv.is_file() else None,
                    bvh=bvh if has_motion else None,
                    speaker=0,
                    has_fingers=False,
                )
            )
        return entries, problems
