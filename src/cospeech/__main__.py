"""``python -m cospeech``: the ``cospeech`` command."""

import sys

from cospeech.cli import main

sys.exit(main())
