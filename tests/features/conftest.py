import shutil
from pathlib import Path

import numpy as np
import pytest

from cospeech.data import Clip

FIXTURE = Path(__file__).parent.parent / "fixtures" / "features_arctic_a0007"


@pytest.fixture(scope="session")
def reference():
    return dict(np.load(FIXTURE / "reference_features.npz"))


@pytest.fixture(scope="session")
def arctic_clip() -> Clip:
    return Clip.from_files(FIXTURE / "clip.wav", FIXTURE / "clip.tsv", speaker=4)


@pytest.fixture
def vectors_file(tmp_path) -> Path:
    # A copy: loading writes the converted matrix beside the text file.
    return Path(shutil.copy(FIXTURE / "vectors.vec", tmp_path / "vectors.vec"))
