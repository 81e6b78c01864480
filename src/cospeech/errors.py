"""The exceptions cospeech raises for bad input.

Every error a user can cause by handing cospeech a bad file or setting is a
:class:`CospeechError`. Messages name the file, the line or field, and what was expected, so the
command line can print them without a traceback.
"""

from __future__ import annotations

from os import PathLike


class CospeechError(Exception):
    """Base class of every error caused by bad input to cospeech."""


class ConfigError(CospeechError, ValueError):
    """A recipe, config entry or registry name is invalid."""


class RegistryError(ConfigError, KeyError):
    """A registry name is unknown, taken twice, or names a class of the wrong kind."""

    def __str__(self) -> str:
        # KeyError would print the message quoted; keep it readable.
        return str(self.args[0]) if self.args else ""


class BVHError(CospeechError, ValueError):
    """A BVH file is malformed.

    Args:
        message: What was wrong and what was expected.
        path: The file, if the text came from one.
        line: 1-based line number of the offending line, if known.
    """

    def __init__(
        self, message: str, path: str | PathLike[str] | None = None, line: int | None = None
    ) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        where = self.path if self.path is not None else "<BVH text>"
        if line is not None:
            where = f"{where}, line {line}"
        super().__init__(f"{where}: {message}")


class MotionError(CospeechError, ValueError):
    """Motion data does not fit the skeleton or representation it is used with."""
