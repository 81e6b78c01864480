import numpy as np

from cospeech.data import read_transcript
from cospeech.data.datamodule import GestureDataModule
from cospeech.data.genea2022 import read_metadata
from cospeech.data.synthetic import write_synthetic_corpus
from cospeech.motion import read_bvh


def test_layout_is_genea_2022(corpus):
    for split, n in (("trn", 6), ("val", 2), ("tst", 1)):
        rows = read_metadata(corpus / split / f"{split}_metadata.csv")
        assert len(rows) == n
        for name, _, _ in rows:
            assert (corpus / split / "wav" / f"{name}.wav").is_file()
            assert (corpus / split / "tsv" / f"{name}.tsv").is_file()
            assert (corpus / split / "bvh" / f"{name}.bvh").is_file() == (split != "tst")
    motion = read_bvh(corpus / "trn" / "bvh" / "trn_synthetic_000.bvh")
    assert motion.skeleton.n_joints == 83 and motion.n_frames == 600 and motion.fps == 30
    words = read_transcript(corpus / "trn" / "tsv" / "trn_synthetic_000.tsv")
    assert len(words) > 20 and all(0 <= w.start <= w.end <= 20 for w in words)


def test_same_seed_same_corpus(tmp_path):
    a = write_synthetic_corpus(tmp_path / "a", {"trn": 1}, seconds=3.0, seed=5)
    b = write_synthetic_corpus(tmp_path / "b", {"trn": 1}, seconds=3.0, seed=5)
    for rel in (
        "trn/wav/trn_synthetic_000.wav",
        "trn/tsv/trn_synthetic_000.tsv",
        "trn/bvh/trn_synthetic_000.bvh",
    ):
        assert (a / rel).read_bytes() == (b / rel).read_bytes()
    c = write_synthetic_corpus(tmp_path / "c", {"trn": 1}, seconds=3.0, seed=6)
    assert (a / "trn/wav/trn_synthetic_000.wav").read_bytes() != (
        c / "trn/wav/trn_synthetic_000.wav"
    ).read_bytes()


def test_motion_is_learnable_from_the_speech(cache):
    # A ridge regression on the loudness and prosody of the last second (per speaker) predicts
    # the gesture channels of held-out clips far better than their mean pose does.
    dm = GestureDataModule(cache)
    dm.setup()
    lags = range(28)

    def design(clips):
        xs, ys = [], []
        for c in clips:
            base = np.c_[c.features[:, :64].mean(axis=1), c.features[:, 104:108]]
            lagged = np.concatenate([np.roll(base, lag, axis=0) for lag in lags], axis=1)
            onehot = np.eye(3)[c.speaker]
            xs.append(np.concatenate([lagged * w for w in onehot], axis=1)[28:])
            ys.append(c.motion[28:])
        x = np.concatenate(xs)
        return np.c_[x, np.ones(len(x))], np.concatenate(ys)

    x_train, y_train = design(dm.clips["trn"])
    x_val, y_val = design(dm.clips["val"])
    weights = np.linalg.solve(x_train.T @ x_train + np.eye(x_train.shape[1]), x_train.T @ y_train)
    moving = np.argsort(y_train[:, :75].var(axis=0))[-6:]  # the most active joint channels
    residual = ((y_val[:, moving] - x_val @ weights[:, moving]) ** 2).mean()
    baseline = ((y_val[:, moving] - y_train[:, moving].mean(axis=0)) ** 2).mean()
    assert residual < 0.4 * baseline, (residual, baseline)
