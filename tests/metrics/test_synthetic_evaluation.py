"""On the synthetic corpus the metrics rank natural < trained tiny model < mean pose."""

import json
import shutil

import numpy as np
import pytest

from cospeech.cli import main
from cospeech.data.datamodule import GestureDataModule
from cospeech.generate import Generator, dataset_inputs
from cospeech.metrics import FGDModel


@pytest.fixture(scope="module")
def candidates(corpus, cache, tiny_checkpoint, tmp_path_factory):
    """Folders of BVH to score against the validation clips' natural motion."""
    root = tmp_path_factory.mktemp("candidates")
    natural = root / "natural_other"  # natural motion of other clips: the training split
    shutil.copytree(corpus / "trn" / "bvh", natural)
    generator = Generator.from_checkpoint(tiny_checkpoint, prenet_dropout=False)
    items = dataset_inputs(corpus, "val")[0]
    generator.generate_to_folder(items, root / "tiny", progress=False)
    # The mean pose of the training motion, held for each validation clip's length.
    data = GestureDataModule(str(cache), train_splits=["trn"], val_splits=["val"], normalize=False)
    data.setup()
    mean = np.concatenate([c.motion for c in data.clips["trn"]]).mean(axis=0)
    (root / "mean_pose").mkdir()
    for clip in data.clips["val"]:
        pose = generator.representation.decode(np.tile(mean, (len(clip.motion), 1)))
        pose.to_bvh(root / "mean_pose" / f"{clip.name}.bvh")
    return root


def test_natural_beats_the_tiny_model_beats_the_mean_pose(corpus, candidates, tmp_path):
    fgd = tmp_path / "fgd30.pt"
    train = ["evaluate", "train-fgd", "--natural", str(corpus / "trn" / "bvh"), "-o", str(fgd)]
    code = main([*train, "--joints", "full", "--steps", "400", "--quiet"])
    assert code == 0 and FGDModel.load(fgd).window == 30
    scores = {}
    for name in ("natural_other", "tiny", "mean_pose"):
        out = tmp_path / name
        args = ["evaluate", "--generated", str(candidates / name)]
        args += ["--natural", str(corpus / "val" / "bvh"), "--audio", str(corpus / "val" / "wav")]
        args += ["--fgd", str(fgd), "--joints", "full", "--out", str(out), "--quiet"]
        assert main([*args, "--plots"] if name == "tiny" else args) == 0
        metrics = json.loads((out / "metrics.json").read_text())["metrics"]
        scores[name] = {k: v["generated"]["mean"] for k, v in metrics.items()}
        assert (out / "metrics.csv").read_text().startswith("metric,set,mean,std,n")
    plots = sorted(p.name for p in (tmp_path / "tiny").glob("*.png"))
    assert plots == ["per_joint_hellinger.png", "per_joint_joint_mae.png", "speed_histogram.png"]
    fgd_key = "fgd (fgd30, 30 fr)"
    for key in (fgd_key, "hellinger (speed)"):
        nat, tiny, mean = (scores[n][key] for n in ("natural_other", "tiny", "mean_pose"))
        assert nat < tiny < mean, (key, nat, tiny, mean)
    # The generated clips pair up with the natural ones by name: a per-joint error exists, and the
    # model's is below the mean pose's.
    assert scores["tiny"]["joint mae (units)"] < scores["mean_pose"]["joint mae (units)"]
    assert "joint mae (units)" not in scores["natural_other"]  # other clips: nothing pairs
    print({n: {k: round(v, 4) for k, v in s.items() if v is not None} for n, s in scores.items()})
