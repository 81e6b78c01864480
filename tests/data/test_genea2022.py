import shutil

import pytest

from cospeech.data.genea2022 import Genea2022Dataset, read_metadata
from cospeech.errors import MetadataError


def test_metadata_rows_and_header(tmp_path):
    path = tmp_path / "trn_metadata.csv"
    path.write_text("name,finger,speaker\ntrn_000,finger_incl,1\ntrn_001,no_finger,17\n\n")
    assert read_metadata(path, n_speakers=17) == [("trn_000", True, 0), ("trn_001", False, 16)]


@pytest.mark.parametrize(
    ("content", "line", "message"),
    [
        ("a,finger_incl,1\nb,no_finger,18\n", 2, "speaker id 18 outside the range 1 to 17"),
        ("a,finger_incl,0\n", 1, "speaker id 0 outside"),
        ("a,finger_incl,1\nb,no_finger,x\n", 2, "is not a whole number"),
        ("a,fingers,1\n", 1, "expected 'finger_incl' or 'no_finger'"),
        ("a,no_finger\n", 1, "expected 3 fields"),
        ("a,no_finger,1\na,no_finger,2\n", 2, "already listed on line 1"),
    ],
)
def test_bad_metadata_names_file_and_line(tmp_path, content, line, message):
    path = tmp_path / "trn_metadata.csv"
    path.write_text(content)
    with pytest.raises(MetadataError, match=message) as info:
        read_metadata(path, n_speakers=17)
    assert info.value.line == line and "trn_metadata.csv" in str(info.value)


def test_missing_files_are_reported_not_fatal(corpus, tmp_path):
    root = shutil.copytree(corpus, tmp_path / "copy")
    (root / "trn" / "wav" / "trn_synthetic_001.wav").unlink()
    (root / "trn" / "bvh" / "trn_synthetic_002.bvh").unlink()
    (root / "trn" / "tsv" / "trn_synthetic_003.tsv").unlink()
    dataset = Genea2022Dataset(root, n_speakers=17)
    assert dataset.splits() == ["trn", "tst", "val"]
    entries, problems = dataset.entries("trn")
    assert [e.name for e in entries] == [
        "trn_synthetic_000",
        "trn_synthetic_003",
        "trn_synthetic_004",
        "trn_synthetic_005",
    ]
    assert entries[1].tsv is None
    assert any("trn_synthetic_001: missing" in p for p in problems)
    assert any("trn_synthetic_002: missing" in p for p in problems)
    # A missing transcript is the entry's tsv None; preprocessing says so once, for features
    # that read transcripts.
    assert not any("trn_synthetic_003" in p for p in problems)
    tst, _ = dataset.entries("tst")
    assert tst[0].bvh is None
