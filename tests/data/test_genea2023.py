"""The GENEA 2023 dyadic layout: metadata, entries, and the synthetic dyadic corpus."""

import numpy as np
import pytest

from cospeech.data.genea2023 import Genea2023Dataset, read_dyadic_metadata
from cospeech.data.synthetic import (
    SyntheticSpeaker,
    synthesize_clip,
    synthesize_dyadic,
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
    assert test.bvh is None and test.interlocutor.bvh is not None
    loaded = test.load()
    assert loaded.motion is None and loaded.interlocutor.motion is not None


def test_the_main_agent_moves_along_with_the_interlocutor(dyadic):
    (entry, _), _ = Genea2023Dataset(dyadic).entries("trn")
    clip = entry.load(sample_rate=None)
    # Recording 0: main speaker 0, interlocutor 1, seed 0 (the writer's rule).
    speakers = SyntheticSpeaker.make(0, 3), SyntheticSpeaker.make(1, 3)
    (audio, _, motion), (other_audio, _, other_motion) = synthesize_dyadic(4.0, *speakers, 0)
    _, _, alone = synthesize_clip(4.0, speakers[0], 0)
    # Read back (16-bit audio, 6-decimal BVH) the files are the recording ...
    np.testing.assert_allclose(clip.audio, audio, atol=1e-4)
    np.testing.assert_allclose(clip.interlocutor.audio, other_audio, atol=1e-4)
    np.testing.assert_allclose(clip.motion.channels, motion.channels, atol=1e-5)
    np.testing.assert_allclose(clip.interlocutor.motion.channels, other_motion.channels, atol=1e-5)
    # ... whose main agent speaks as alone but moves with the interlocutor's strokes.
    _, _, other_alone = synthesize_clip(4.0, speakers[1], 1)
    np.testing.assert_array_equal(other_motion.channels, other_alone.channels)
    sk = motion.skeleton
    arm = sk.rotation_columns(sk.index("b_r_forearm"))
    added = np.abs(motion.channels[:, arm] - alone.channels[:, arm]).max(axis=1)
    other_moves = np.abs(other_motion.channels[:, arm] - other_motion.channels[0, arm]).max(axis=1)
    assert added.max() > 5  # degrees
    assert np.corrcoef(added, other_moves)[0, 1] > 0.5


def test_missing_interlocutor_files_leave_the_recording_out(dyadic, tmp_path):
    import shutil

    root = shutil.copytree(dyadic, tmp_path / "copy")
    (root / "trn" / "interloctr" / "wav" / "trn_dyadic_000.wav").unlink()
    (root / "trn" / "main-agent" / "tsv" / "trn_dyadic_001.tsv").unlink()
    entries, problems = Genea2023Dataset(root).entries("trn")
    assert [e.name for e in entries] == ["trn_dyadic_001"]
    assert problems[0].startswith("trn/interloctr/trn_dyadic_000: missing ")
    assert len(problems) == 1  # the missing transcript is entries[0].tsv None
    assert entries[0].tsv is None
