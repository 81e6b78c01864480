"""ONNX export: the exported graphs run in ONNX Runtime and give PyTorch's motion."""

import subprocess
import sys

import numpy as np
import pytest
import torch

from cospeech.errors import CheckpointError
from cospeech.generate import Generator, dataset_inputs
from cospeech.onnx import OnnxGenerator

pytest.importorskip("onnxruntime", reason="the onnx extra: pip install 'cospeech[onnx]'")
pytest.importorskip("onnxscript", reason="the onnx extra: pip install 'cospeech[onnx]'")


def export(checkpoint, out):
    done = subprocess.run(
        [sys.executable, "-m", "cospeech", "export", "--checkpoint", str(checkpoint),
         "--format", "onnx", "-o", str(out)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.fixture(scope="module", params=["tiny", "tiny_realtime"])
def exported(request, tmp_path_factory):
    """(checkpoint, export folder, what the command printed) of the preset's and realtime's.

    Trained ones, as users export them (the demo's 600 steps; the suite trains them anyway).
    """
    fixture = {"tiny": "tiny_checkpoint", "tiny_realtime": "tiny_realtime_checkpoint"}
    checkpoint = request.getfixturevalue(fixture[request.param])
    out = tmp_path_factory.mktemp(f"onnx_{request.param}")
    return checkpoint, out, export(checkpoint, out)


def test_export_writes_the_graphs_and_plain_files(exported):
    import onnx

    _, out, printed = exported
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "arrays.npz", "cospeech.json", "decoder_step.onnx", "encoder.onnx", "postnet.onnx",
    ]  # fmt: skip
    assert "exported the tacotron2" in printed
    for name in ("encoder", "decoder_step", "postnet"):
        onnx.checker.check_model(str(out / f"{name}.onnx"))


def test_onnx_runtime_gives_the_pytorch_motion(exported, corpus):
    checkpoint, out, _ = exported
    runtime = OnnxGenerator(out, prenet_dropout=False)
    generator = Generator.from_checkpoint(checkpoint, prenet_dropout=False)
    item = dataset_inputs(corpus, "val")[0][0]
    clip = generator.clip(item)
    features = generator.features(clip)
    ours = runtime.values(features)
    with torch.no_grad():
        theirs = generator.model.generate(
            torch.from_numpy(features)[None], prenet_dropout=False, keep_alignments=False
        )
    theirs = theirs.postnet[0].double().numpy()
    if generator.motion_std is not None:
        theirs = theirs * generator.motion_std + generator.motion_mean
    assert ours.shape == theirs.shape == (clip.n_frames, generator.model.out_dim)
    assert np.abs(ours - theirs).max() <= 1e-4
    # The whole way, smoothing and the skeleton's channels included.
    motion = runtime.generate(item.wav, item.tsv, item.speaker)
    np.testing.assert_allclose(motion.channels, generator.generate_many([item])[0].channels,
                               atol=1e-2, rtol=0)  # fmt: skip
    assert motion.skeleton.names == generator.representation.skeleton.names


def test_the_seeds_dropout_runs_in_the_runtime_too(exported, corpus):
    _, out, _ = exported
    features = np.random.default_rng(0).normal(size=(40, OnnxGenerator(out).meta["in_dim"]))
    features = features.astype(np.float32)
    plain = OnnxGenerator(out, prenet_dropout=False).values(features)
    a, b = (OnnxGenerator(out, prenet_dropout=True, seed=s).values(features) for s in (1, 1))
    c = OnnxGenerator(out, prenet_dropout=True, seed=2).values(features)
    np.testing.assert_array_equal(a, b)  # the same seed, the same masks
    assert np.abs(a - c).max() > 0 and np.abs(a - plain).max() > 0 and np.isfinite(a).all()


def test_what_cannot_be_exported_or_read_says_so(flow_checkpoint, tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "cospeech", "export", "--checkpoint", str(flow_checkpoint),
         "-o", str(tmp_path / "x")],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 1 and len(lines) == 1 and "flow network is not exported" in lines[0]
    with pytest.raises(CheckpointError, match="not a cospeech ONNX export"):
        OnnxGenerator(tmp_path)
    done = subprocess.run(
        [sys.executable, "-m", "cospeech", "export", "--checkpoint", str(flow_checkpoint),
         "-o", str(flow_checkpoint)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 1 and "is a file; expected a folder" in done.stderr


def test_an_export_missing_a_graph_is_named(exported, tmp_path):
    import shutil

    _, out, _ = exported
    partial = tmp_path / "partial"
    shutil.copytree(out, partial)
    (partial / "postnet.onnx").unlink()
    with pytest.raises(CheckpointError, match=r"the export lacks postnet\.onnx"):
        OnnxGenerator(partial)


def test_another_familys_export_is_refused_by_the_tacotron2_runtime(exported, tmp_path):
    """A family's own graphs (GestureNetwork.onnx_graphs) export, but this runtime runs one form."""
    import json
    import shutil

    _, out, _ = exported
    other = tmp_path / "other"
    shutil.copytree(out, other)
    meta = json.loads((other / "cospeech.json").read_text())
    meta["family"] = "gru"
    for key in ("window", "states", "prenet"):
        del meta[key]
    (other / "cospeech.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match=r"'gru' family's export is not the Tacotron2"):
        OnnxGenerator(other)


def test_the_avatar_pages_onnx_snippet_runs(exported, corpus):
    from pathlib import Path

    _, out, _ = exported
    text = (Path(__file__).parents[1] / "docs" / "avatars.md").read_text(encoding="utf-8")
    code = [b.split("```")[0] for b in text.split("```python\n")[1:]][-1]
    item = dataset_inputs(corpus, "val")[0][0]
    code = code.replace('"exported/"', repr(str(out))).replace('"speech.wav"', repr(str(item.wav)))
    code = code.replace('"speech.tsv"', repr(str(item.tsv))).replace("speaker=0", "speaker=1")
    namespace = {}
    exec(code, namespace)
    assert namespace["motion"].n_frames == 599


def test_a_broken_export_is_caught_as_pytorchs_is(exported, corpus, monkeypatch):
    """The one codec: ONNX Runtime's output gets the same finiteness check as PyTorch's."""
    from cospeech.errors import GenerationError

    _, out, _ = exported
    runtime = OnnxGenerator(out, prenet_dropout=False)
    item = dataset_inputs(corpus, "val")[0][0]
    monkeypatch.setattr(runtime, "network", lambda f: np.full((len(f), 78), np.nan, np.float32))
    with pytest.raises(GenerationError, match="the model's output is not finite"):
        runtime.generate(item.wav, item.tsv, item.speaker)
