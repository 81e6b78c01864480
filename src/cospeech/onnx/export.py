"""``export_onnx``: a checkpoint as ONNX graphs and plain-data files.

The graphs are the family's own (:meth:`~cospeech.models.GestureNetwork.onnx_graphs`; the
Tacotron2 family's encoder, decoder step and postnet, :mod:`cospeech.models.tacotron2.onnx_graphs`,
where the window rule the runtime follows is described). What the checkpoint knows besides its
weights (the feature pipeline and statistics, the representation, the skeleton) is written here,
as plain JSON and NPZ, the same for every family.
"""

from __future__ import annotations

import json
import logging
import warnings
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from cospeech.errors import CospeechError, OutputError

__all__ = ["FORMAT", "export_onnx"]

#: ``cospeech.json``'s ``format``; its ``version`` changes with the graphs' inputs.
FORMAT = "cospeech-onnx"
VERSION = 1


def export_onnx(checkpoint: str | PathLike[str], out: str | PathLike[str]) -> dict[str, Any]:
    """Exports a checkpoint into the folder ``out`` (created).

    It holds the family's graphs (the Tacotron2 family's ``encoder.onnx``, ``decoder_step.onnx``
    and ``postnet.onnx``), ``cospeech.json`` (what the family says its runtime needs, such as
    the window rule and the states' sizes; the feature pipeline and representation) and
    ``arrays.npz`` (the statistics, and the word vectors where the checkpoint embeds them).

    Returns:
        What ``cospeech.json`` holds.

    Raises:
        GenerationError: The checkpoint's family is not exported (only the Tacotron2 family
            with a locality window is; the flow family is not).
        OutputError: ``out`` cannot be written.
    """
    from cospeech.inference import InferenceCheckpoint

    contents = InferenceCheckpoint.read(checkpoint)
    network = contents.build_network()
    codec = contents.codec(smoothing=None)
    codec.check_network(network.in_dim, network.out_dim, contents.source)
    exported = network.eval().float().onnx_graphs()
    bundle = contents.bundle
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the folder: {exc.strerror or exc}", folder) from exc
    for name, graph in exported.graphs.items():
        time_axes: dict[str, dict[int, Any]] | None = None
        if graph.free_time:
            frames_dim = torch.export.Dim("frames", min=1, max=10**7)
            time_axes = {i: {1: frames_dim} for i in graph.inputs}
        _export(graph.module, graph.args, folder / name, graph.inputs, graph.outputs, time_axes)
    meta: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "family": network.family(),
        "in_dim": network.in_dim,
        "out_dim": network.out_dim,
        "fps": codec.fps,
        "sample_rate": codec.sample_rate,
        **exported.meta,
        "smoothing": contents.smoothing,
        "normalize_motion": codec.motion_mean is not None,
        "bundle": _plain_bundle(bundle),
    }
    arrays = {
        "feature_mean": codec.stats.mean,
        "feature_std": codec.stats.std,
    }
    if codec.motion_mean is not None and codec.motion_std is not None:
        arrays["motion_mean"], arrays["motion_std"] = codec.motion_mean, codec.motion_std
    matrix = (bundle.get("word_vectors") or {}).get("matrix")
    if isinstance(matrix, torch.Tensor):
        arrays["word_vectors"] = matrix.float().numpy()
    np.savez(folder / "arrays.npz", **arrays)  # type: ignore[arg-type]
    (folder / "cospeech.json").write_text(json.dumps(meta, indent=1), encoding="utf-8")
    return meta


def _plain_bundle(bundle: dict[str, Any]) -> dict[str, Any]:
    """The bundle as JSON data: the word vectors' matrix goes to ``arrays.npz``."""
    plain = dict(bundle)
    vectors = plain.get("word_vectors")
    if isinstance(vectors, dict) and "matrix" in vectors:
        plain["word_vectors"] = {**vectors, "matrix": "arrays.npz:word_vectors"}
    plain.pop("recipe", None)
    return plain


def _export(
    module: nn.Module,
    args: tuple[Tensor, ...],
    path: Path,
    inputs: list[str],
    outputs: list[str],
    dynamic: dict[str, dict[int, Any]] | None,
) -> None:
    quiet = logging.getLogger("torch.onnx")
    level = quiet.level
    quiet.setLevel(logging.ERROR)  # its notes on torchvision's operators, absent here
    with warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")  # the exporter's notes on its own internals
        try:
            program = torch.onnx.export(
                module,
                args,
                input_names=inputs,
                output_names=outputs,
                dynamic_shapes=None if dynamic is None else tuple(dynamic.values()),
                dynamo=True,
                external_data=False,
                verbose=False,
            )
        except Exception as exc:  # the exporter's own errors are many kinds
            raise CospeechError(f"export: {path.name}: torch.onnx.export failed: {exc}") from exc
        finally:
            quiet.setLevel(level)
    assert program is not None
    program.save(str(path))
    if dynamic is not None:
        _free_time_axis(path)


def _free_time_axis(path: Path) -> None:
    """Marks the outputs' time axis as free, as the inputs' is.

    The exporter writes the LSTM's output length as the example's (40 frames); ONNX Runtime
    runs any length but warns on every call that the shape differs from the model's.
    """
    import onnx

    model = onnx.load(str(path))
    for output in model.graph.output:
        dims = output.type.tensor_type.shape.dim
        if len(dims) > 1 and dims[1].HasField("dim_value"):
            dims[1].dim_param = "frames"
    del model.graph.value_info[:]  # the intermediate shapes, some fixed the same way
    onnx.save(model, str(path))
