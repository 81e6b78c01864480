"""``cospeech transcribe``: word timings (GENEA's TSV or a TextGrid) from speech audio."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cospeech.cli.base import Subparsers
from cospeech.errors import InputFileError, UsageError
from cospeech.options import output_file

if TYPE_CHECKING:
    from cospeech.transcribe import Transcriber, Transcription

__all__ = ["add_parser", "add_transcribe_options", "report", "run", "transcriber_of"]

_DEFAULT = "pocketsphinx"  # cospeech.transcribe.DEFAULT_BACKEND, without importing it here


def add_transcribe_options(parser: argparse.ArgumentParser) -> None:
    """``--transcribe [BACKEND]`` and ``--transcribe-model DIR`` (generate, preprocess)."""
    parser.add_argument(
        "--transcribe",
        nargs="?",
        const=_DEFAULT,
        metavar="BACKEND",
        help=f"word timings from the audio for recordings without a transcript (backend: "
        f"{_DEFAULT} when none is named, or faster_whisper; `cospeech transcribe --help`)",
    )
    parser.add_argument(
        "--transcribe-model",
        metavar="DIR",
        help="the backend's model folder (faster_whisper: a CTranslate2 Whisper model)",
    )


def transcriber_of(
    backend: str, model: str | None = None, language: str | None = None, no_fit: bool = False
) -> Transcriber:
    """The backend a command line names, with its model folder, language and fit check."""
    from cospeech.transcribe import PocketSphinx, load_transcriber

    options: dict[str, Any] = {"model": model}
    if no_fit:
        if backend != "pocketsphinx":
            raise UsageError("--no-fit-check: for pocketsphinx's alignment only")
        return PocketSphinx(model, misfit=None)
    if language is not None:
        if backend == "pocketsphinx":
            raise UsageError("--language: pocketsphinx's model is US English; it takes none")
        options["language"] = None if language == "auto" else language
    return load_transcriber(backend, **options)


def report(result: Transcription, wav: str, quiet: bool = False) -> None:
    """The notes of a transcription as warnings naming the recording; unplaced words listed."""
    for note in result.notes:
        print(f"cospeech: warning: {wav}: {note}", file=sys.stderr)
    if result.unaligned and not quiet:
        shown = " ".join(result.unaligned[:20])
        more = f" ... ({len(result.unaligned) - 20} more)" if len(result.unaligned) > 20 else ""
        print(f"cospeech: {wav}: not placed: {shown}{more}", file=sys.stderr)


def add_parser(sub: Subparsers) -> None:
    """The ``transcribe`` command."""
    p = sub.add_parser(
        "transcribe",
        help="word timings from speech: transcription, or forced alignment of a known text",
        description="Writes the words of SPEECH.wav with their times, as GENEA's transcript "
        "TSV (start, end, word) or a Praat TextGrid, for the recipes that read a transcript. "
        "Without --text the words are recognised from the audio; with --text or --text-file "
        "the given words are placed on it (forced alignment), and words that cannot be placed "
        "are reported. Backends: pocketsphinx (offline, English, its model in its wheel: pip "
        "install 'cospeech[sphinx]'; transcribes and aligns), faster_whisper (a Whisper model "
        "folder of your own: pip install 'cospeech[whisper]'; transcribes).",
    )
    p.add_argument("wav", metavar="SPEECH.wav", help="the recording (any rate; stereo is mixed)")
    p.add_argument("-o", "--out", required=True, help="the .tsv (or .TextGrid) to write")
    p.add_argument(
        "--format",
        choices=("tsv", "textgrid"),
        help="what to write (default: a TextGrid for -o NAME.TextGrid, else TSV)",
    )
    p.add_argument("--backend", default=_DEFAULT, help="the backend (default: %(default)s)")
    p.add_argument(
        "--model",
        metavar="DIR",
        help="the backend's model: faster_whisper's CTranslate2 folder (default: "
        "$COSPEECH_WHISPER_MODEL); pocketsphinx's acoustic model folder (default: the wheel's)",
    )
    p.add_argument(
        "--language",
        help="faster_whisper: the language spoken (default: en; auto to detect it)",
    )
    text = p.add_mutually_exclusive_group()
    text.add_argument("--text", help="what is said: align these words instead of transcribing")
    text.add_argument("--text-file", metavar="FILE", help="the same, from a UTF-8 text file")
    p.add_argument(
        "--no-fit-check",
        action="store_true",
        help="pocketsphinx alignment: keep words whose sound fits the audio poorly (they are "
        "left out by default; conversational or synthetic speech trips the check more often)",
    )
    p.add_argument("--quiet", action="store_true", help="no list of the words not placed")
    p.set_defaults(func=run)


def _text(args: argparse.Namespace) -> str | None:
    if args.text_file is None:
        return args.text  # type: ignore[no-any-return]
    path = Path(args.text_file)
    if not path.is_file():
        raise InputFileError("no such file", path)
    try:
        return path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputFileError("not UTF-8 text; save the text as UTF-8", path) from None


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech transcribe``; returns the exit status."""
    from cospeech.data.transcript import write_transcript
    from cospeech.transcribe import text_tokens, transcribe_file

    out = output_file(args.out, "-o/--out")
    textgrid = out.suffix.lower() == ".textgrid"
    if args.format is not None and (args.format == "textgrid") != textgrid:
        wanted = "name it .TextGrid" if args.format == "textgrid" else "a TSV is not named so"
        raise UsageError(f"--format {args.format} and -o {out.name}: {wanted}")
    if not Path(args.wav).is_file():
        raise InputFileError("no such file", args.wav)
    text = _text(args)
    if text is not None and not text_tokens(text):
        where = "--text" if args.text_file is None else f"--text-file {args.text_file}"
        raise UsageError(f"{where}: no words to align (it is empty or only punctuation)")
    transcriber = transcriber_of(args.backend, args.model, args.language, args.no_fit_check)
    result = transcribe_file(args.wav, None, transcriber, text)
    report(result, args.wav, args.quiet)
    if text is not None and not result.words:
        print(
            f"cospeech: none of the text placed on {args.wav}; {out} not written", file=sys.stderr
        )
        return 1
    write_transcript(result.words, out, result.duration)
    print(f"wrote {out}: {result.summary()}")
    return 0
