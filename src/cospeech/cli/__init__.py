"""The ``cospeech`` command: a module per command, each its arguments beside its handler.

``main`` (:mod:`cospeech.cli.main`) loads plugins, builds the parser from every command
module's ``add_parser`` and runs the handler inside the one error boundary: a user's mistake
ends in one line and an exit status, never a traceback.
"""

from cospeech.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
