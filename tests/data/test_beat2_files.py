"""BEAT2's recording ids, split file and TextGrid words."""

from __future__ import annotations

import pytest

from cospeech.data.beat2 import parse_beat2_name, read_split_file, read_textgrid_words
from cospeech.errors import MetadataError, TranscriptError

GRID = """File type = "ooTextFile"
Object class = "TextGrid"

xmin = 0
xmax = 2.5
tiers? <exists>
size = 2
item []:
    item [1]:
        class = "IntervalTier"
        name = "{words}"
        xmin = 0
        xmax = 2.5
        intervals: size = 3
        intervals [1]:
            xmin = 0
            xmax = 0.4
            text = ""
        intervals [2]:
            xmin = 0.4
            xmax = 1.1
            text = "hello"
        intervals [3]:
            xmin = 1.1
            xmax = 2.5
            text = "world"
    item [2]:
        class = "IntervalTier"
        name = "phones"
        xmin = 0
        xmax = 2.5
        intervals: size = 1
        intervals [1]:
            xmin = 0
            xmax = 2.5
            text = "HH"
"""


@pytest.mark.parametrize(
    ("stem", "speaker", "kind", "emotion"),
    [
        ("2_scott_0_1_1", 2, "speech", "neutral"),
        ("2_scott_0_64_64", 2, "speech", "neutral"),
        ("2_scott_0_65_65", 2, "speech", "happiness"),
        ("10_kieks_0_80_80", 10, "speech", "anger"),
        ("1_wayne_0_86_86", 1, "speech", "sadness"),
        ("1_wayne_0_103_103", 1, "speech", "fear"),
        ("1_wayne_0_118_118", 1, "speech", "disgust"),
        ("2_scott_1_3_3", 2, "conversation", None),
    ],
)
def test_a_recording_id_is_read_token_by_token(stem, speaker, kind, emotion):
    name = parse_beat2_name(stem)
    assert (name.speaker, name.speaker_index, name.kind, name.emotion) == (
        speaker, speaker - 1, kind, emotion,
    )  # fmt: skip


def test_the_type_is_its_own_token_not_the_start_numbers():
    """Loaders from BEAT's code take the type from the start number's token: 0_3_3 is a speech."""
    speech, conversation = parse_beat2_name("2_scott_0_3_3"), parse_beat2_name("2_scott_1_0_0")
    assert speech.kind == "speech" and conversation.kind == "conversation"


@pytest.mark.parametrize(
    ("stem", "message"),
    [
        ("2_scott_0_1", "4 tokens, expected <speaker>_<name>_<type>_<start>_<end>"),
        ("x_scott_0_1_1", "speaker 'x' is not a number"),
        ("0_scott_0_1_1", "speaker ids start at 1"),
        ("2_scott_5_1_1", r"type '5', expected 0 \(speech\) or 1 \(conversation\)"),
    ],
)
def test_a_bad_recording_id_is_named(stem, message):
    with pytest.raises(MetadataError, match=message):
        parse_beat2_name(stem)


def test_the_split_file(tmp_path):
    path = tmp_path / "train_test_split.csv"
    path.write_text("id,type\n2_scott_0_1_1,train\n2_scott_0_2_2,test\n2_scott_1_3_3,additional\n")
    assert read_split_file(path) == {
        "2_scott_0_1_1": "train", "2_scott_0_2_2": "test", "2_scott_1_3_3": "additional",
    }  # fmt: skip
    path.write_text("id,type\n2_scott_0_1_1,training\n")
    with pytest.raises(MetadataError, match=r"line 2: type 'training': expected one of train"):
        read_split_file(path)
    path.write_text("id,type\n2_scott_0_1_1,train\n2_scott_0_1_1,val\n")
    with pytest.raises(MetadataError, match="already listed on line 2"):
        read_split_file(path)
    with pytest.raises(MetadataError, match="split file not found"):
        read_split_file(tmp_path / "absent.csv")


def test_textgrid_words(tmp_path):
    path = tmp_path / "a.TextGrid"
    path.write_text(GRID.format(words="words"))
    words = read_textgrid_words(path)
    assert [(w.start, w.end, w.text) for w in words] == [(0.4, 1.1, "hello"), (1.1, 2.5, "world")]
    path.write_text(GRID.format(words="Word"))  # another aligner's spelling
    assert [w.text for w in read_textgrid_words(path)] == ["hello", "world"]


def test_a_textgrid_without_words_or_broken_is_named(tmp_path):
    path = tmp_path / "a.TextGrid"
    path.write_text(GRID.format(words="syllables"))
    with pytest.raises(
        TranscriptError, match=r"a\.TextGrid: no word tier: .*tiers: syllables, phones"
    ):
        read_textgrid_words(path)
    path.write_text('File type = "ooTextFile"\nObject class = "TextGrid"\nxmin = 0\n')
    with pytest.raises(TranscriptError, match="not a TextGrid Praat reads") as caught:
        read_textgrid_words(path)
    assert "\n" not in str(caught.value)
    with pytest.raises(TranscriptError, match="file not found"):
        read_textgrid_words(tmp_path / "absent.TextGrid")
