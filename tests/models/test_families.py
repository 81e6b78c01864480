"""The model protocol's contract, over every registered family."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from cospeech.models import NETWORKS
from cospeech.testing import check_network


@pytest.mark.parametrize("family", NETWORKS.names())
def test_every_family_keeps_the_protocol(family):
    check_network(NETWORKS.get(family))


MOVED = {
    **{f"cospeech.nn.{m}": f"cospeech.execution.{m}" for m in (
        "fused", "deferred", "teacher_forced", "free_run", "context_split", "gates", "product",
        "quantize", "dropout",
    )},
    "cospeech.nn.tacotron2": "cospeech.models.tacotron2.layers",
    "cospeech.nn.prenet": "cospeech.models.tacotron2.prenet",
    "cospeech.models.tacotron2_gesture": "cospeech.models.tacotron2.network",
    "cospeech.models.reference": "cospeech.models.tacotron2.reference",
}  # fmt: skip


@pytest.mark.parametrize(("old", "new"), MOVED.items())
def test_old_module_paths_import_the_moved_modules(old, new):
    assert importlib.import_module(old) is importlib.import_module(new)


def test_the_networks_and_inference_import_no_lightning():
    code = (
        "import sys, cospeech.models, cospeech.execution.quantize, cospeech.generate, "
        "cospeech.stream, cospeech.onnx; "
        "print(sorted(m for m in sys.modules if m.split('.')[0].endswith('lightning')))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "[]", done.stderr
