"""The command's entry point: plugins first, the parser, and the one error boundary."""

from __future__ import annotations

import argparse
import re
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TextIO

from cospeech import __version__
from cospeech.cli import (
    bvh_info,
    convert,
    demo,
    evaluate,
    export,
    generate,
    leaderboard,
    lightning,
    listing,
    preprocess,
    render,
    retarget,
    stream,
    synthetic,
    transcribe,
)
from cospeech.cli.base import CommandParser
from cospeech.errors import CospeechError, Terminated, UsageError

__all__ = ["COMMANDS", "build_parser", "main"]

#: The command modules (each ``add_parser`` and ``run``), in the order ``--help`` lists them;
#: Lightning's subcommands come after the demo.
COMMANDS = (
    demo, generate, export, stream, evaluate, leaderboard, render, listing, bvh_info, convert,
    retarget, transcribe, preprocess, synthetic,
)  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``cospeech`` command: each command module adds its own."""
    parser = CommandParser(
        prog="cospeech",
        description="Co-speech gesture generation: speech audio + transcript + speaker -> BVH.",
    )
    parser.add_argument("--version", action="version", version=f"cospeech {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of input errors")
    parser.add_argument(  # main() takes it off the line before parsing: here for --help
        "--import",
        metavar="MODULE",
        action="append",
        dest="imports",
        help="import a module (name, or .py file) that registers your own parts, before any "
        "command; repeatable, and accepted anywhere on the line. Installed packages register "
        "theirs through 'cospeech.parts' entry points, loaded always",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo.add_parser(sub)
    lightning.add_parsers(sub)
    for command in COMMANDS[1:]:
        command.add_parser(sub)
    return parser


def _take_imports(argv: list[str]) -> tuple[list[str], list[str]]:
    """``--import MODULE`` options (anywhere on the line) and the arguments without them."""
    modules: list[str] = []
    rest: list[str] = []
    it = iter(argv)
    for arg in it:
        if arg == "--import":
            value = next(it, None)
            if value is None or value.startswith("-"):
                raise UsageError("--import: expected a module name or a .py file after it")
            modules.append(value)
        elif arg.startswith("--import="):
            modules.append(arg.split("=", 1)[1])
        else:
            rest.append(arg)
    return modules, rest


def _load_plugins(modules: Sequence[str]) -> int:
    from cospeech.plugins import import_modules, load_entry_points

    load_entry_points()
    import_modules(modules)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (0 done, 1 failed, 2 usage, 130 Ctrl-C, 143 SIGTERM)."""
    given = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in given
    lightning = bool(given) and given[0] in ("fit", "validate", "test", "predict")
    prog = f"cospeech {given[0]}" if lightning else "cospeech"
    shown = warnings.showwarning
    warnings.showwarning = _warning_line  # cospeech's own warnings as one line, like errors
    # SIGTERM (a scheduler, `timeout`, `docker stop`) ends the command as Ctrl-C does, exit 143;
    # a handler an embedding program installed is left alone, as are all handlers when called
    # from a thread other than the main one (only the main thread may set them).
    terminate = threading.current_thread() is threading.main_thread()
    terminate = terminate and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    if terminate:
        signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        return _reporting(lambda: _run(given), debug, prog)
    finally:
        warnings.showwarning = shown
        if terminate:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated


_PACKAGE = str(Path(__file__).resolve().parent)
_DEFAULT_SHOWWARNING = warnings.showwarning


_PACKAGE = str(Path(__file__).resolve().parent.parent)
_DEFAULT_SHOWWARNING = warnings.showwarning


def _warning_line(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """``cospeech: warning: ...`` for warnings raised in cospeech; others as Python shows them."""
    if not str(Path(filename).resolve()).startswith(_PACKAGE):
        _DEFAULT_SHOWWARNING(message, category, filename, lineno, file, line)
        return
    print(f"cospeech: warning: {_one_line(message)}", file=sys.stderr if file is None else file)


def _run(given: list[str]) -> int:
    modules, argv = _take_imports([a for a in given if a != "--debug"])  # main() read it
    _load_plugins(modules)  # the user's parts first: recipes and checkpoints may name them
    if argv and argv[0] in ("fit", "validate", "test", "predict"):
        return lightning.run(argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    return int(args.func(args))


# What str.splitlines() breaks at, and other control characters: shown escaped, so that an
# error quoting a user's value ("\r", a newline in a file name) stays one line.
_CONTROL = re.compile("[\x00-\x1f\x7f\x85\u2028\u2029]")


def _one_line(text: object) -> str:
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], str(text))


def _reporting(command: Callable[[], int], debug: bool, prog: str) -> int:
    """The one boundary: what a user can cause ends in one line and an exit status.

    ``CospeechError`` (bad input, a failed write) prints ``prog: error: ...`` and gives 1, a
    :class:`UsageError` (an option) 2, an ``OSError`` that escaped with a file name 1, and
    Ctrl-C ``prog: interrupted`` and 130 (files are written atomically, so nothing is half
    done). ``--debug`` raises instead, for the traceback.
    """
    try:
        return command()
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        if debug:
            raise
        print(f"{prog}: terminated (SIGTERM)", file=sys.stderr)
        return 143
    except UsageError as exc:
        if debug:
            raise
        print(f"{exc.prog or prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except CospeechError as exc:
        if debug:
            raise
        for line in exc.lines:  # several problems found at once: one line each
            print(f"{prog}: error: {_one_line(line)}", file=sys.stderr)
        return 1
    except OSError as exc:  # a system error outside cospeech's own checks: say where
        if debug:
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{prog}: error: {_one_line(f'{where}{exc.strerror or exc}')}", file=sys.stderr)
        return 1
    except MemoryError:
        if debug:
            raise
        print(
            f"{prog}: error: out of memory (an input or option far larger than expected?)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
