"""FGD networks by name: GENEA 2022's embedding net, provenance in files and reports."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from cospeech.metrics import (
    FGD_NETWORKS,
    FGDModel,
    GeneaEmbeddingNet,
    MotionAutoencoder,
    evaluate_folders,
    file_digest,
    load_folder,
    train_fgd_model,
)

from .genea2022_data import write_genea2022_files

# FGD/embedding_net.py's EmbeddingNet(174, window), as its code gives them (run once, here):
# parameter count, and the shape of every weight of more than one dimension, in order.
GENEA_PARAMETERS = {30: 268358, 60: 399038, 90: 529718}
GENEA_WEIGHTS = [
    (128, 174, 3), (64, 128, 3), (64, 64, 4), (32, 64, 3), (256, "flat"), (128, 256), (32, 128),
    (64, 32), ("4w", 64), (4, 32, 3), (32, 32, 3), (32, 32, 3), (174, 32, 3),
]  # fmt: skip
FLAT = {30: 320, 60: 800, 90: 1280}


@pytest.mark.parametrize("window", sorted(GENEA_PARAMETERS))
def test_genea_network_has_the_scripts_layers(window: int) -> None:
    net = GeneaEmbeddingNet(174, window)
    assert sum(p.numel() for p in net.parameters()) == GENEA_PARAMETERS[window]
    sizes = {"flat": FLAT[window], "4w": 4 * window}
    expected = [tuple(sizes.get(d, d) for d in w) for w in GENEA_WEIGHTS]  # type: ignore[call-overload]
    assert [tuple(v.shape) for v in net.state_dict().values() if v.dim() > 1] == expected
    x = torch.randn(4, window, 174)
    net.eval()
    assert net.encode(x).shape == (4, 32)
    assert net(x).shape == x.shape
    # `nn.LeakyReLU(True)` between the linear layers: slope 1.0, the identity.
    slopes = [m.negative_slope for m in net.encoder_out if isinstance(m, torch.nn.LeakyReLU)]
    assert slopes == [1.0, 1.0]


def test_windows_too_short_for_genea_are_refused() -> None:
    with pytest.raises(ValueError, match="12 frames or more"):
        GeneaEmbeddingNet(174, 11)
    assert set(FGD_NETWORKS) == {"cospeech", "genea2022"}


def test_old_files_still_load(tmp_path: Path) -> None:
    # A file of the first FGD format (cospeech's network, no provenance) still loads.
    net = MotionAutoencoder(6, 16)
    payload = {
        "format": "cospeech-fgd-1",
        "state_dict": net.state_dict(),
        "channels": 6,
        "window": 16,
        "latent": 32,
        "hidden": 128,
        "mean": torch.zeros(6),
        "std": torch.ones(6),
        "joints": ["a", "b"],
        "fps": 30.0,
        "stride": 5,
    }
    torch.save(payload, tmp_path / "old.pt")
    model = FGDModel.load(tmp_path / "old.pt")
    assert model.protocol == "default" and model.trained_on == {} and model.window == 16


@pytest.fixture(scope="module")
def genea_files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("genea2022_fgd")
    write_genea2022_files(root)
    return root


def test_genea_fgd_on_protocol_positions_and_reports_name_it(
    genea_files: Path, tmp_path: Path
) -> None:
    natural = load_folder(genea_files / "natural", protocol="genea2022")
    model, loss = train_fgd_model(
        [s.positions for s in natural],
        natural[0].joints,
        window=30,
        steps=20,
        network="genea2022",
        protocol="genea2022",
        trained_on={"natural": "n", "clips": 3},
    )
    assert model.stride == 15 and loss > 0
    path = tmp_path / "genea30.pt"
    model.save(path)
    loaded = FGDModel.load(path)
    assert isinstance(loaded.network, GeneaEmbeddingNet)
    assert loaded.trained_on["clips"] == 3 and loaded.trained_on["steps"] == 20
    report = evaluate_folders(
        genea_files / "noisy", genea_files / "natural", fgd=[path], protocol="genea2022"
    )
    (used,) = report.settings["fgd"]
    assert used["sha256"] == file_digest(path) and used["network"] == "genea2022"
    assert report.metrics["fgd (genea30, 30 fr)"]["generated"].mean > 0
    with pytest.raises(Exception, match="trained on 'genea2022'-protocol positions"):
        evaluate_folders(genea_files / "noisy", genea_files / "natural", fgd=[path])


def test_cli_trains_genea_fgd_and_evaluate_prints_its_provenance(
    genea_files: Path, tmp_path: Path
) -> None:
    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "cospeech.cli", "evaluate", *args, "--quiet"],
            capture_output=True,
            text=True,
            timeout=300,
        )

    fgd = tmp_path / "g.pt"
    natural = str(genea_files / "natural")
    trained = run(
        "train-fgd", "--natural", natural, "-o", str(fgd), "--network", "genea2022", "--steps", "20"
    )
    assert trained.returncode == 0, trained.stderr
    assert "genea2022 FGD network over 3 clips, 83 joints (default positions)" in trained.stdout
    trained = run(
        "train-fgd", "--natural", natural, "-o", str(fgd), "--network", "genea2022",
        "--protocol", "genea2022", "--steps", "30",
    )  # fmt: skip
    assert "58 joints (genea2022 positions)" in trained.stdout, trained.stderr
    out = tmp_path / "eval"
    done = run(
        "--generated", str(genea_files / "smoothed"), "--natural", natural, "--fgd", str(fgd),
        "--protocol", "genea2022", "--out", str(out),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    line = next(x for x in done.stdout.splitlines() if x.startswith("FGD "))
    assert file_digest(fgd)[:16] in line and "genea2022 network" in line
    assert f"trained on 3 clips of {Path(natural).resolve()}" in line
    saved = json.loads((out / "metrics.json").read_text())
    assert saved["settings"]["fgd"][0]["sha256"] == file_digest(fgd)
