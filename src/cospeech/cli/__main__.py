"""``python -m cospeech.cli``: the ``cospeech`` command (as ``python -m cospeech``)."""

import sys

from cospeech.cli.main import main

sys.exit(main())
