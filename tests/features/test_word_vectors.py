import os
import time

import numpy as np
import pytest

from cospeech.errors import InputFileError
from cospeech.features import WordVectors


def test_vec_is_converted_once_then_memory_mapped(vectors_file):
    first = WordVectors.load(vectors_file)
    assert len(first) == 12 and first.dim == 300
    converted = vectors_file.with_name("vectors.vec.vectors.npy")
    assert converted.is_file() and vectors_file.with_name("vectors.vec.words.txt").is_file()
    stamp = converted.stat().st_mtime_ns
    second = WordVectors.load(vectors_file)
    assert isinstance(second.matrix, np.memmap)
    assert converted.stat().st_mtime_ns == stamp  # not rewritten
    np.testing.assert_array_equal(second.get("Yeah"), first.get("Yeah"))
    assert second.get("zxqvword") is None and "Yeah" in second


def test_newer_text_file_rebuilds_the_copy(tmp_path):
    path = tmp_path / "v.vec"
    path.write_text("1 2\na 1 2\n")
    assert WordVectors.load(path).get("a").tolist() == [1, 2]
    time.sleep(0.01)
    path.write_text("1 2\na 3 4\n")
    os.utime(path, None)
    assert WordVectors.load(path).get("a").tolist() == [3, 4]


def test_fasttext_bin_with_subword_vectors(tmp_path):
    from gensim.models.fasttext import FastText, save_facebook_model

    sentences = [["gesture", "speech", "motion"], ["speech", "gestures", "moving"]] * 20
    model = FastText(sentences, vector_size=8, min_count=1, epochs=2, seed=1, workers=1)
    save_facebook_model(model, str(tmp_path / "m.bin"))
    plain = WordVectors.load(tmp_path / "m.bin")
    subword = WordVectors.load(tmp_path / "m.bin", subword_oov=True)
    assert plain.dim == 8 and plain.get("speech") is not None
    assert plain.get("gesturing") is None
    oov = subword.get("gesturing")
    assert oov is not None and oov.shape == (8,) and np.abs(oov).sum() > 0


@pytest.mark.parametrize("content", ["not a header\n", "2 3\nonly 1 2\n"])
def test_bad_files_name_the_file(tmp_path, content):
    path = tmp_path / "bad.vec"
    path.write_text(content)
    with pytest.raises(InputFileError, match=r"bad\.vec"):
        WordVectors.load(path)
    with pytest.raises(InputFileError, match="not found"):
        WordVectors.load(tmp_path / "missing.vec")
