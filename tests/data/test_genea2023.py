"""The GENEA 2023 dyadic layout: metadata, entries, and the synthetic dyadic corpus."""

import numpy as np
import pytest

from cospeech.data.genea2023 import Genea2023Dataset, read_dyadic_metadata
from cospeech.data.synthetic import (
    SyntheticSpeaker,
    listener_nods,
    synthesize_clip,
    write_synthetic_dyadic_corpus,
)
from cospeech.errors import MetadataError

HEADER = "fname,main_speaker_id,main_has_finger,ilocutor_speaker_id,ilocutor_has_finger\n"


@pytest.fixture(scope="module")
def dyadic(tmp_path_factory):
    root = tmp_path_factory.mktemp("dyadic")
    return write_synthetic_dyadic_corpus(root, clips={"trn": 2, "tst": 1}, seconds=4.0)


def test_metadata_rows(tmp_path):
    path = tmp_path / "trn_metadata.csv"
    path.write_text(
        HEADER + "trn_000,1,finger_incl,2,no_finger\n\ntrn_001,3,no_finger,1,finger_incl\n"
    )
    rows = read_dyadic_metadata(path, n_speakers=3)
    assert [(r.name, r.main_speaker, r.interlocutor_speaker) for r in rows] == [
        ("trn_000", 0, 1),
        ("trn_001", 2, 0),
    ]
    assert (rows[0].main_has_fingers, rows[0].interlocutor_has_fingers) == (True, False)


@pytest.mark.parametrize(
    "text, line, message",
    [
        ("trn_000,1,finger_incl,2,no_finger\n", 1, "expected the header"),
        ("", None, "got 'an empty file'"),
        (HEADER + "trn_000,1,finger_incl,2\n", 2, "expected 5 fields"),
        (HEADER + "trn_000,1,fingers,2,no_finger\n", 2, "finger field 'fingers'"),
        (HEADER + "trn_000,1,no_finger,0,no_finger\n", 2, "speaker id 0 outside the range 1 to 3"),
        (HEADER + "trn_000,one,no_finger,1,no_finger\n", 2, "speaker id 'one' is not a whole"),
        (
            HEADER + "trn_000,1,no_finger,2,no_finger\ntrn_000,2,no_finger,1,no_finger\n",
            3,
            "already listed on line 2",
        ),
    ],
)
def test_bad_metadata_names_the_file_and_line(tmp_path, text, line, message):
    path = tmp_path / "trn_metadata.csv"
    path.write_text(text)
    with pytest.raises(MetadataError, match=message) as info:
        read_dyadic_metadata(path, n_speakers=3)
    assert info.value.line == line and "trn_metadata.csv" in str(info.value)


def test_synthetic_dyadic_corpus_reads_back_with_both_parties(dyadic):
    dataset = Genea2023Dataset(dyadic)
    assert Genea2023Dataset.is_layout(dyadic)
    assert dataset.splits() == ["trn", "tst"]
    entries, problems = dataset.entries("trn")
    assert problems == [] and [e.name for e in entries] == ["trn_dyadic_000", "trn_dyadic_001"]
    clip = entries[1].load()
    assert clip.interlocutor is not None
    assert (clip.speaker, clip.interlocutor.speaker) == (1, 2)
    assert clip.motion is not None and clip.interlocutor.motion is not None
    assert clip.n_frames == clip.interlocutor.n_frames == 119
    (test,), _ = dataset.entries("tst")
    assert test.main.bvh is None and test.interlocutor.bvh is not None
    loaded = test.load()
    assert loaded.motion is None and loaded.interlocutor.motion is not None


def test_the_main_agent_nods_to_the_interlocutors_speech(dyadic):
    (entry, _), _ = Genea2023Dataset(dyadic).entries("trn")
    clip = entry.load(sample_rate=None)
    # The same clip without its interlocutor: recording 0's seed and speaker (module rule).
    _, _, alone = synthesize_clip(4.0, SyntheticSpeaker.make(0, 3), 0)
    sk = clip.motion.skeleton
    head = sk.index("b_head")
    pitch = sk.rotation_columns(head)[sk.rotation_order(head).index("X")]
    added = clip.motion.channels[:, pitch] - alone.channels[:, pitch]
    expected = listener_nods(clip.interlocutor.audio, len(added), clip.sample_rate)
    # The wav is 16-bit and the BVH has 6 decimals: equal to that precision.
    np.testing.assert_allclose(added, expected, atol=0.05)
    assert expected.max() > 5  # the nods are there, not a rounding error
    others = [j for j in range(sk.n_channels) if j != pitch]
    np.testing.assert_allclose(
        clip.motion.channels[:, others], alone.channels[:, others], atol=1e-5
    )


def test_missing_interlocutor_files_leave_the_recording_out(dyadic, tmp_path):
    import shutil

    root = shutil.copytree(dyadic, tmp_path / "copy")
    (root / "trn" / "interloctr" / "wav" / "trn_dyadic_000.wav").unlink()
    (root / "trn" / "main-agent" / "tsv" / "trn_dyadic_001.tsv").unlink()
    entries, problems = Genea2023Dataset(root).entries("trn")
    assert [e.name for e in entries] == ["trn_dyadic_001"]
    assert problems[0].startswith("trn/interloctr/trn_dyadic_000: missing ")
    assert problems[1].startswith("trn/main-agent/trn_dyadic_001: no transcript")
    assert entries[0].main.tsv is None
