"""The exceptions cospeech raises for bad input.

Every error a user can cause by handing cospeech a bad file or setting is a
:class:`CospeechError`. Messages name the file, the line or field, and what was expected, so the
command line can print them without a traceback.
"""

from __future__ import annotations

from os import PathLike


class CospeechError(Exception):
    """Base class of every error caused by bad input to cospeech.

    An error that found several problems lists each in :attr:`lines`; the command prints one
    ``error:`` line per problem (a value quoted inside a line stays escaped on it).
    """

    @property
    def lines(self) -> list[str]:
        """The problems, one message each (most errors have one: the message)."""
        return [str(self)]


class Terminated(BaseException):
    """The process was asked to stop (SIGTERM: a scheduler, ``timeout``, ``docker stop``).

    Like ``KeyboardInterrupt`` a ``BaseException``, so no ``except Exception`` swallows it; the
    ``cospeech`` command ends with exit status 143 (128 + SIGTERM) after saving what it can.
    """


class ConfigError(CospeechError, ValueError):
    """A recipe, config entry or registry name is invalid."""


class GenerationOptionError(ConfigError):
    """A generation option the network's family does not take.

    Args:
        message: What is wrong, naming the family's options.
        option: The option's name (``steps``, ``prenet_dropout``, ...).
    """

    def __init__(self, message: str, option: str) -> None:
        super().__init__(message)
        self.option = option


class UsageError(ConfigError):
    """A command-line option has a value it cannot take; the command exits with status 2.

    Args:
        message: What is wrong and what was expected.
        prog: The (sub)command whose option it is, for the message's prefix.
    """

    def __init__(self, message: str, prog: str | None = None) -> None:
        super().__init__(message)
        self.prog = prog


class RegistryError(ConfigError, KeyError):
    """A registry name is unknown, taken twice, or names a class of the wrong kind."""

    def __str__(self) -> str:
        # KeyError would print the message quoted; keep it readable.
        return str(self.args[0]) if self.args else ""


class InputFileError(CospeechError, ValueError):
    """A data file is malformed; the message names the file, the line, and what was expected.

    Args:
        message: What was wrong and what was expected.
        path: The file.
        line: 1-based line number, if the problem is on one line.
    """

    def __init__(
        self, message: str, path: str | PathLike[str] | None = None, line: int | None = None
    ) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        if self.path is None and line is None:
            super().__init__(message)
            return
        where = self.path if self.path is not None else "<input>"
        if line is not None:
            where = f"{where}, line {line}"
        super().__init__(f"{where}: {message}")


class BVHError(InputFileError):
    """A BVH file is malformed."""


class TranscriptError(InputFileError):
    """A transcript (TSV of word timings) is malformed."""


class AudioError(InputFileError):
    """An audio file is missing, empty or unreadable."""


class MetadataError(InputFileError):
    """A dataset metadata file is malformed."""


class CheckpointError(InputFileError):
    """A checkpoint is unreadable, incomplete, or names parts that are not registered."""


class OutputError(InputFileError):
    """An output cannot be written: its folder is missing or read-only, or the disk is full."""


class TrainingError(CospeechError, RuntimeError):
    """Training cannot go on safely (a non-finite loss); the message names the step and batch."""


class GenerationError(CospeechError, RuntimeError):
    """Generation gave no usable motion (non-finite output); the message names the clip."""


class MotionError(CospeechError, ValueError):
    """Motion data does not fit the skeleton or representation it is used with."""


class RetargetError(MotionError):
    """Motion cannot be put on a character: no joint in common, or a map against the hierarchy."""


class JointMapError(InputFileError):
    """A joint map file (YAML) is malformed or names joints the skeletons do not have."""
