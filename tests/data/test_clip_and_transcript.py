import numpy as np
import pytest
import soundfile

from cospeech.data import Clip, audio_frame_count, read_transcript
from cospeech.errors import AudioError, TranscriptError


def test_frame_rule():
    assert audio_frame_count(176400, 44100) == 119  # 4.0 s: 121 spectral, 119 prosody frames
    assert audio_frame_count(44100 * 60, 44100) == 1800
    assert audio_frame_count(10, 44100) == 0


def test_transcript_keeps_real_world_rows(tmp_path):
    path = tmp_path / "t.tsv"
    path.write_bytes(
        "0\t0.5\tYeah,\r\n0.5\t1\tthere is\n\n1\t1.2\t \n1.2\t1.4\t\n1.4\t2\tcafé\n".encode()
    )
    words = read_transcript(path)
    assert [w.text for w in words] == ["Yeah,", "there is", " ", "", "café"]
    assert words[1].start == 0.5 and words[1].end == 1.0


@pytest.mark.parametrize(
    ("content", "line", "message"),
    [
        (b"0\t0.5\tok\n0.5\t1.0\n", 2, "expected 3 tab-separated fields"),
        (b"0\tx\tok\n", 1, "end time 'x' is not a number"),
        (b"0.9\t0.5\tok\n", 1, "end time 0.5 is before start time 0.9"),
        (b"-1\t0.5\tok\n", 1, "must be a non-negative number"),
        (b"0\t0.5\tcaf\xe9\n", 1, "not UTF-8"),
    ],
)
def test_bad_transcripts_name_file_and_line(tmp_path, content, line, message):
    path = tmp_path / "bad.tsv"
    path.write_bytes(content)
    with pytest.raises(TranscriptError, match=message) as info:
        read_transcript(path)
    assert info.value.line == line and "bad.tsv" in str(info.value)


@pytest.mark.parametrize("subtype", ["PCM_16", "FLOAT"])
def test_int16_and_float32_wavs_read_alike(tmp_path, subtype):
    """BEAT2's 16-kHz WAVs come in both kinds."""
    tone = (0.4 * np.sin(np.arange(16000) / 7.0)).astype(np.float32)
    soundfile.write(tmp_path / "a.wav", tone, 16000, subtype=subtype)
    clip = Clip.from_files(tmp_path / "a.wav", sample_rate=16000)
    assert clip.sample_rate == 16000 and clip.audio.dtype == np.float32
    assert np.abs(clip.audio - tone).max() < 1e-4


def test_an_mp3_named_wav_is_refused_in_one_line(tmp_path):
    """One of BEAT2's public example WAVs is an MP3: libsndfile would read it as audio."""
    soundfile.write(tmp_path / "2_scott_0_1_1.wav", np.zeros(16000, np.float32), 16000,
                    format="MP3")  # fmt: skip
    with pytest.raises(
        AudioError, match=r"2_scott_0_1_1\.wav: named \.wav but holds MP3"
    ) as caught:
        Clip.from_files(tmp_path / "2_scott_0_1_1.wav", sample_rate=16000)
    assert "\n" not in str(caught.value)


def test_audio_rules(tmp_path):
    t = np.arange(22050) / 22050
    stereo = np.stack([np.sin(2 * np.pi * 220 * t), np.zeros_like(t)], axis=1) * 0.5
    soundfile.write(tmp_path / "s.wav", stereo, 22050)
    with pytest.warns(UserWarning) as record:
        clip = Clip.from_files(tmp_path / "s.wav")
    messages = " ".join(str(w.message) for w in record)
    assert "2 channels mixed down" in messages and "resampled from 22050 Hz to 44100 Hz" in messages
    assert clip.sample_rate == 44100 and abs(len(clip.audio) - 44100) <= 1
    assert abs(np.abs(clip.audio).max() - 0.25) < 0.01
    soundfile.write(tmp_path / "empty.wav", np.zeros((0, 1)), 44100)
    with pytest.raises(AudioError, match="no samples"):
        Clip.from_files(tmp_path / "empty.wav")
    (tmp_path / "corrupt.wav").write_bytes(b"RIFF0000WAVEjunk")
    with pytest.raises(AudioError, match=r"corrupt\.wav: cannot read audio"):
        Clip.from_files(tmp_path / "corrupt.wav")
    with pytest.raises(AudioError, match=r"missing\.wav"):
        Clip.from_files(tmp_path / "missing.wav")
