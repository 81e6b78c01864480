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


REMOVED = [
    *(f"cospeech.nn.{m}" for m in (
        "fused", "deferred", "teacher_forced", "free_run", "context_split", "gates", "product",
        "quantize", "dropout", "tacotron2", "prenet",
    )),
    "cospeech.models.tacotron2_gesture", "cospeech.models.reference", "cospeech.nn.attention",
]  # fmt: skip


@pytest.mark.parametrize("old", REMOVED)
def test_the_old_module_paths_are_gone(old):
    """0.2 removed the re-export modules and moved the attention package (see the CHANGELOG)."""
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module(old)


def test_execution_is_a_torch_only_bottom_layer():
    """Its modules import nothing of cospeech's but each other: no family, no part."""
    code = (
        "import importlib, pkgutil, sys, cospeech.execution as e; "
        "[importlib.import_module(f'cospeech.execution.{m.name}') for m in "
        "pkgutil.iter_modules(e.__path__)]; "
        "print(sorted({m for m in sys.modules if m.startswith('cospeech.') "
        "and not m.startswith('cospeech.execution')}))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_the_networks_and_inference_import_no_lightning():
    code = (
        "import sys, cospeech.models, cospeech.execution.quantize, cospeech.generate, "
        "cospeech.stream, cospeech.onnx; "
        "print(sorted(m for m in sys.modules if m.split('.')[0].endswith('lightning')))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "[]", done.stderr
