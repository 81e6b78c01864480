"""Word vectors (fastText) read through gensim, converted once and memory-mapped afterwards.

The seed parses ``crawl-300d-2M.vec`` (2M words x 300, 4.5 GB of text) line by line into a dict
on every run. Here gensim reads the text file once and it is stored beside it as a plain numpy
matrix (``<file>.vectors.npy``) and a word list (``<file>.words.txt``); later loads memory-map
the matrix, so they take a second instead of minutes and worker processes share the memory.
(gensim's own native format pickles Python objects; these two files are plain data, loaded
with ``allow_pickle=False``.)
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cospeech.atomic import atomic_path
from cospeech.errors import InputFileError

__all__ = ["WordVectors"]


class WordVectors:
    """A word -> vector lookup; unknown words give None (the caller's zeros) or subword vectors.

    Args:
        words: The vocabulary, row order of ``matrix``.
        matrix: ``(len(words), dim)`` float32 vectors (may be memory-mapped).
        subwords: A gensim ``FastTextKeyedVectors`` to build vectors of unknown words from
            their character n-grams (fastText ``.bin`` models), or None.
    """

    def __init__(self, words: list[str], matrix: NDArray[np.float32], subwords: Any = None) -> None:
        if matrix.ndim != 2 or len(words) != len(matrix):
            raise ValueError(
                f"{len(words)} words need a ({len(words)}, dim) matrix, got {matrix.shape}"
            )
        self.words = words
        self.matrix = matrix
        self.index = {w: i for i, w in enumerate(words)}
        self.subwords = subwords

    @property
    def dim(self) -> int:
        """Vector size."""
        return int(self.matrix.shape[1])

    def __contains__(self, word: object) -> bool:
        return word in self.index

    def __len__(self) -> int:
        return len(self.words)

    def get(self, word: str) -> NDArray[np.float32] | None:
        """The word's vector; for unknown words a subword vector if available, else None."""
        i = self.index.get(word)
        if i is not None:
            return np.asarray(self.matrix[i], dtype=np.float32)
        if self.subwords is not None and word:
            return np.asarray(self.subwords.get_vector(word), dtype=np.float32)
        return None

    @classmethod
    def load(
        cls, path: str | PathLike[str], subword_oov: bool = False, cache: bool = True
    ) -> WordVectors:
        """Loads a word2vec-format text file (``.vec``, fastText's) or a fastText ``.bin`` model.

        A text file is converted on first use (atomically; ``cache=False`` skips writing) and
        memory-mapped from then on; the copy is rebuilt when the text file is newer.

        Args:
            path: The ``.vec``/``.txt`` or ``.bin`` file.
            subword_oov: With a ``.bin`` model, give unknown words their subword vectors.
            cache: Write the converted copy beside a text file.

        Raises:
            InputFileError: If the file is missing or not in a format gensim reads.
        """
        path = Path(path)
        if not path.is_file():
            raise InputFileError("word vector file not found", path)
        if path.suffix == ".bin":
            from gensim.models.fasttext import load_facebook_vectors

            try:
                model = load_facebook_vectors(str(path))
            except (ValueError, OSError, EOFError, AssertionError) as exc:
                raise InputFileError(f"not a fastText .bin model: {exc}", path) from exc
            return cls(list(model.index_to_key), model.vectors, model if subword_oov else None)
        words_file = path.with_name(path.name + ".words.txt")
        matrix_file = path.with_name(path.name + ".vectors.npy")
        fresh = matrix_file.is_file() and matrix_file.stat().st_mtime >= path.stat().st_mtime
        if fresh and words_file.is_file():
            return cls(
                words_file.read_text(encoding="utf-8").split("\n"), _load_matrix(matrix_file)
            )
        from gensim.models import KeyedVectors

        _check_header(path)  # gensim allocates what the header claims before reading a row
        try:
            kv = KeyedVectors.load_word2vec_format(str(path), binary=False, unicode_errors="ignore")
        except (ValueError, OSError, EOFError, UnicodeDecodeError, IndexError) as exc:
            raise InputFileError(
                f"not a word2vec text file ('<count> <dim>', then 'word v1 ... vdim' rows): {exc}",
                path,
            ) from exc
        words = list(kv.index_to_key)
        if cache:
            _write_atomically(words_file, matrix_file, words, kv.vectors)
            return cls(words, _load_matrix(matrix_file))
        return cls(words, kv.vectors)

    def __repr__(self) -> str:
        return f"WordVectors({len(self)} words x {self.dim})"


def _check_header(path: Path) -> None:
    """Refuses a ``<count> <dim>`` header that the file is too small to hold.

    Raises:
        InputFileError: Naming the header and what the file can hold.
    """
    with open(path, "rb") as f:
        first = f.readline(200).decode("utf-8", errors="replace").split()
    if len(first) != 2 or not all(t.isdigit() for t in first):
        raise InputFileError(
            f"line 1: expected the header '<count> <dim>' (two whole numbers), got "
            f"{' '.join(first)[:80]!r}",
            path,
        )
    rows, dim = int(first[0]), int(first[1])
    if rows < 1 or not 1 <= dim <= 100_000:
        raise InputFileError(
            f"line 1: header '{rows} {dim}': expected 1+ words of 1 to 100000 values", path
        )
    # A row holds a word and `dim` numbers, each with a separator: at least 2 * dim + 2 bytes.
    needed = rows * (2 * dim + 2)
    size = path.stat().st_size
    if needed > size:
        raise InputFileError(
            f"line 1: the header claims {rows} words of {dim} values (at least {needed} bytes), "
            f"but the file has {size} bytes; the header is wrong or the file is cut short",
            path,
        )


def _load_matrix(path: Path) -> NDArray[np.float32]:
    """The converted copy, memory-mapped; a file that is no float matrix is an error."""
    try:
        matrix = np.load(path, mmap_mode="r", allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise InputFileError(
            f"not a converted word-vector matrix ({exc}); delete it to convert again", path
        ) from exc
    if matrix.ndim != 2 or matrix.dtype.kind != "f":
        raise InputFileError(
            f"expected a 2-d float matrix, got {matrix.dtype} of shape {matrix.shape}; delete it "
            "to convert again",
            path,
        )
    return matrix  # type: ignore[no-any-return]


def _write_atomically(
    words_file: Path, matrix_file: Path, words: list[str], matrix: NDArray[np.float32]
) -> None:
    # The word list goes in last, and a load needs both, so an interrupted conversion is redone.
    words_file.unlink(missing_ok=True)
    with atomic_path(matrix_file) as tmp, open(tmp, "wb") as f:
        np.save(f, np.asarray(matrix, dtype=np.float32), allow_pickle=False)
    with atomic_path(words_file) as tmp:
        tmp.write_text("\n".join(words), encoding="utf-8")
