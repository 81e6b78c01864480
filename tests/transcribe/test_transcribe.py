"""Word timings from speech: PocketSphinx on speech made here, the CLI, generate and preprocess."""

from __future__ import annotations

import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from cospeech.data.transcript import Word, read_transcript
from cospeech.errors import ConfigError
from cospeech.testing import check_part
from cospeech.transcribe import (
    TRANSCRIBERS,
    FasterWhisper,
    PocketSphinx,
    Transcriber,
    Transcription,
    load_transcriber,
    text_tokens,
    transcribe_file,
)
from cospeech.transcribe.pronounce import guess_pronunciation, number_words
from tests.transcribe.speech import RATE, spoken_words, write_wav

pytest.importorskip("pocketsphinx", reason="the sphinx extra: pip install 'cospeech[sphinx]'")

WORDS = "the weather is lovely today and we are going to the park with my friends".split()  # noqa: SIM905


@pytest.fixture(scope="module")
def speech(tmp_path_factory) -> tuple[Path, list[Word]]:
    audio, truth = spoken_words(WORDS)
    return write_wav(tmp_path_factory.mktemp("speech") / "speech.wav", audio), truth


@pytest.fixture(scope="module")
def sphinx() -> PocketSphinx:
    return PocketSphinx()


def cospeech(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "cospeech.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def onset_errors(words: list[Word], truth: list[Word]) -> np.ndarray:
    assert [w.text.lower() for w in words] == [w.text for w in truth]
    return np.array([abs(w.start - t.start) for w, t in zip(words, truth, strict=True)])


# -- the text ---------------------------------------------------------------------------------
def test_text_tokens_drop_punctuation_and_keep_inner_apostrophes():
    assert text_tokens("Well -- it's 10 o’clock, isn't it? So-called!") == [
        "Well", "it's", "10", "o'clock", "isn't", "it", "So", "called",
    ]  # fmt: skip
    assert text_tokens(" ... ") == []


@pytest.mark.parametrize(
    ("token", "words"),
    [
        ("0", "zero"),
        ("42", "forty two"),
        ("100", "one hundred"),
        ("1984", "nineteen eighty four"),
        ("1900", "nineteen hundred"),
        ("2005", "two thousand five"),
        ("2024", "twenty twenty four"),
        ("1000000", "one million"),
        ("ten", None),
    ],
)
def test_numbers_are_read_out(token, words):
    assert number_words(token) == (None if words is None else words.split())


def test_guessed_pronunciations_use_the_acoustic_model_s_phones(sphinx):
    decoder = sphinx._decoder("align")
    phones = _phones()
    for word in ("zorblatville", "gesturebased", "quixotry", "xylophonics", "tchotchke"):
        guess = guess_pronunciation(word, decoder.lookup_word)
        assert guess, word
        assert set(guess.split()) <= phones, (word, guess)
    # Two dictionary words joined are read as the two.
    assert guess_pronunciation("gesturebased", decoder.lookup_word) == (
        f"{decoder.lookup_word('gesture')} {decoder.lookup_word('based')}"
    )
    assert guess_pronunciation("ñññ", decoder.lookup_word) is None


def _phones() -> set[str]:
    """The acoustic model's phones (the list its binary mdef holds): CMUdict's ARPAbet."""
    names = "AA AE AH AO AW AY B CH D DH EH ER EY F G HH IH IY JH K L M N NG OW OY P R S SH T TH"
    return set(f"{names} UH UW V W Y Z ZH".split())


# -- alignment and transcription ----------------------------------------------------------------
def test_forced_alignment_places_every_word_near_where_it_was_said(speech, sphinx):
    wav, truth = speech
    result = transcribe_file(wav, backend=sphinx, text=" ".join(WORDS))
    errors = onset_errors(result.words, truth)
    assert np.median(errors) <= 0.05 and np.mean(errors <= 0.1) >= 0.9, errors
    assert result.unaligned == [] and result.notes == []


def test_transcription_finds_most_words_with_their_times(speech, sphinx):
    wav, truth = speech
    result = transcribe_file(wav, backend=sphinx)
    heard = [w.text for w in result.words]
    found = [w for w in truth if w.text in heard]
    assert len(found) >= 0.7 * len(truth), heard
    for t in found:  # each word found is where it was said
        near = [w for w in result.words if w.text == t.text and abs(w.start - t.start) < 0.15]
        assert near, (t, result.words)
    assert result.confidence is not None and len(result.confidence) == len(result.words)


def test_words_the_audio_lacks_are_reported_not_dropped(speech, sphinx):
    wav, _ = speech
    text = " ".join(WORDS) + " and then we will eat some ice cream at the harbour"
    result = transcribe_file(wav, backend=sphinx, text=text)
    placed = [w.text for w in result.words]
    assert sorted(placed + result.unaligned) == sorted(text_tokens(text))
    assert len(placed) >= 0.8 * len(WORDS)
    assert {"ice", "cream", "harbour"} <= set(result.unaligned)
    assert any("not found in the audio" in note for note in result.notes), result.notes


def test_a_text_of_another_recording_places_nothing(speech, sphinx):
    wav, _ = speech
    other = "I would like to order a large pizza with extra cheese and mushrooms please"
    result = transcribe_file(wav, backend=sphinx, text=other)
    assert result.words == [] and result.unaligned == text_tokens(other)
    assert result.notes and (
        "could not be placed" in result.notes[-1] or "does not match" in result.notes[-1]
    )


def test_silence_gives_no_words_and_says_so(tmp_path, sphinx):
    wav = write_wav(tmp_path / "silence.wav", np.zeros(RATE * 2, np.float32))
    for text in (None, "hello there"):
        result = transcribe_file(wav, backend=sphinx, text=text)
        assert result.words == []
        assert result.unaligned == ([] if text is None else ["hello", "there"])
        assert any("silent" in note for note in result.notes)


@pytest.mark.parametrize("kind", ["notes", "held"])
def test_music_is_not_taken_for_speech(tmp_path, sphinx, kind):
    t = np.arange(RATE * 8) / RATE
    rng = np.random.default_rng(0)
    if kind == "notes":  # a note each half second, with a drum
        music = np.zeros_like(t)
        for k in range(16):
            f, on = 220 * 2 ** (rng.integers(12) / 12), (t >= k / 2) & (t < k / 2 + 0.5)
            for h in (1, 2, 3, 4):
                music[on] += np.sin(2 * np.pi * f * h * t[on]) / h * np.exp(-3 * (t[on] - k / 2))
        music = 0.2 * music + 0.15 * rng.standard_normal(len(t)) * np.exp(-30 * (t % 0.25))
    else:  # a chord held
        music = 0.1 * sum(np.sin(2 * np.pi * f * t) for f in (220.0, 277.2, 329.6))
    wav = write_wav(tmp_path / "music.wav", music.astype(np.float32))
    result = transcribe_file(wav, backend=sphinx)
    said = " ".join(result.notes)
    assert any(
        note in said for note in ("low confidence", "not speech", "no words were recognised")
    ), (result.words, result.notes)


def test_a_file_is_not_emptied_when_nothing_of_the_text_is_placed(speech, sphinx, tmp_path):
    kept = tmp_path / "kept.tsv"
    kept.write_text("0\t1\tmine\n")
    other = "I would like to order a large pizza with extra cheese and mushrooms please"
    result = transcribe_file(speech[0], kept, backend=sphinx, text=other)
    assert result.words == [] and kept.read_text() == "0\t1\tmine\n"


def test_an_empty_text_is_refused(speech, sphinx):
    with pytest.raises(ConfigError, match="no words"):
        transcribe_file(speech[0], backend=sphinx, text=" , ")


# -- the contract kit -----------------------------------------------------------------------------
def test_pocketsphinx_keeps_the_transcriber_contract():
    check_part(PocketSphinx)


def test_a_transcribe_only_backend_says_it_cannot_align():
    class Heard(Transcriber):
        def transcribe(self, audio):
            return Transcription([Word(0.1, 0.2, "hi")], len(audio) / self.sample_rate, "heard")

    with pytest.raises(ConfigError, match="does not align"):
        Heard().align(np.zeros(RATE, np.float32), "hi")


# -- faster-whisper: the model folder, and the package seen through a stand-in -------------------
def test_faster_whisper_without_a_model_says_what_to_give(tmp_path, monkeypatch):
    monkeypatch.delenv("COSPEECH_WHISPER_MODEL", raising=False)
    audio = np.zeros(RATE, np.float32)
    with pytest.raises(ConfigError, match="--model DIR"):
        FasterWhisper().transcribe(audio)
    with pytest.raises(ConfigError, match="no such folder"):
        FasterWhisper(str(tmp_path / "absent")).transcribe(audio)
    with pytest.raises(ConfigError, match=r"no model\.bin"):
        FasterWhisper(str(tmp_path)).transcribe(audio)


def _whisper_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "faster-whisper-tiny"
    folder.mkdir()
    for name in ("model.bin", "config.json", "tokenizer.json"):
        (folder / name).write_text("{}")
    return folder


def test_faster_whisper_loads_from_the_folder_only_and_keeps_its_word_times(tmp_path, monkeypatch):
    calls = {}

    class WhisperModel:  # the package's class, as far as cospeech uses it
        def __init__(self, path, **options):
            calls["init"] = (path, options)

        def transcribe(self, audio, **options):
            calls["transcribe"] = options
            w = types.SimpleNamespace
            if len(audio) < 2 * RATE:  # the contract's short clips: nothing heard
                return iter([]), w(language="en", language_probability=0.99)
            segments = [
                w(words=[w(start=0.5, end=0.8, word=" Hello", probability=0.9)]),
                w(
                    words=[
                        w(start=1.0, end=1.3, word=" world.", probability=0.7),
                        w(start=1.3, end=1.3, word=" ", probability=0.1),
                    ]
                ),
            ]
            return iter(segments), w(language="en", language_probability=0.99)

    monkeypatch.setitem(
        sys.modules, "faster_whisper", types.SimpleNamespace(WhisperModel=WhisperModel)
    )
    folder = _whisper_folder(tmp_path)
    backend = FasterWhisper(str(folder))
    result = backend.transcribe(np.zeros(RATE * 2, np.float32))
    assert calls["init"][0] == str(folder) and calls["init"][1]["local_files_only"] is True
    assert calls["transcribe"]["word_timestamps"] is True
    assert result.words == [Word(0.5, 0.8, "Hello"), Word(1.0, 1.3, "world.")]
    assert result.confidence == [0.9, 0.7]
    check_part(backend)  # the contract, through the stand-in
    with pytest.raises(ConfigError, match="does not align"):
        backend.align(np.zeros(RATE, np.float32), "hello")


def test_every_registered_backend_is_listed():
    assert {"pocketsphinx", "faster_whisper"} <= set(TRANSCRIBERS.names())
    assert isinstance(load_transcriber("pocketsphinx"), PocketSphinx)
    run = cospeech("list", "transcriber")
    assert run.returncode == 0 and "faster_whisper, pocketsphinx" in run.stdout


# -- the command -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--text", " ; "], "--text: no words to align"),
        (["--backend", "whisperx"], "unknown transcriber 'whisperx'"),
        (["--backend", "faster_whisper"], "needs a model folder on disk"),
        (["--language", "de"], "--language: pocketsphinx's model is US English"),
        (["--format", "textgrid"], "--format textgrid and -o out.tsv"),
        (["--text-file", "absent.txt"], "absent.txt: no such file"),
        (["--model", "."], "pocketsphinx cannot load its model from ."),
        (["--backend", "faster_whisper", "--no-fit-check"], "--no-fit-check: for pocketsphinx"),
    ],
)
def test_cospeech_transcribe_refuses_in_one_line(
    speech, tmp_path, args, message, monkeypatch, capsys
):
    from cospeech.cli import main

    monkeypatch.delenv("COSPEECH_WHISPER_MODEL", raising=False)
    monkeypatch.chdir(tmp_path)  # in-process: the refusals need no model loaded
    status = main(["transcribe", str(speech[0]), "-o", "out.tsv", *args])
    err = capsys.readouterr().err
    assert status != 0 and message in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "out.tsv").exists()


def test_cospeech_transcribe_of_no_audio_or_another_text_writes_nothing(speech, tmp_path):
    (tmp_path / "notes.wav").write_text("not audio")
    run = cospeech("transcribe", tmp_path / "notes.wav", "-o", tmp_path / "out.tsv")
    assert run.returncode != 0 and "notes.wav" in run.stderr and "Traceback" not in run.stderr
    other = "I would like to order a large pizza with extra cheese and mushrooms please"
    (tmp_path / "out.tsv").write_text("0\t1\tkept\n")
    run = cospeech("transcribe", speech[0], "-o", tmp_path / "out.tsv", "--text", other)
    assert run.returncode == 1 and "not written" in run.stderr, run.stderr
    assert (tmp_path / "out.tsv").read_text() == "0\t1\tkept\n"  # left as it was


# -- generation and preprocessing from plain audio ----------------------------------------------
def test_generator_generate_transcribes_in_python(speech, tiny_checkpoint, tmp_path):
    from cospeech import Generator

    wav, _ = speech
    generator = Generator.from_checkpoint(tiny_checkpoint)
    kept = tmp_path / "kept.tsv"
    motion = generator.generate(wav, kept, transcribe="pocketsphinx")
    assert kept.is_file() and len(read_transcript(kept)) >= 10
    assert np.allclose(motion.channels, generator.generate(wav, kept).channels)
    with pytest.raises(ConfigError, match="exists"):
        generator.generate(wav, kept, transcribe="pocketsphinx")
    silent = generator.generate(wav)  # no transcript: zero text features, another motion
    assert not np.allclose(motion.channels, silent.channels)


def test_preprocess_transcribes_clips_without_a_transcript_once(speech, tmp_path):
    from cospeech.data.cache import preprocess
    from cospeech.data.synthetic import write_synthetic_corpus

    root = write_synthetic_corpus(tmp_path / "corpus", {"trn": 2, "val": 1}, seconds=6.0)
    spoken = root / "trn" / "wav" / "trn_synthetic_000.wav"
    spoken.write_bytes(speech[0].read_bytes())  # one clip speaks English
    for tsv in (root / "trn" / "tsv").glob("*.tsv"):
        tsv.unlink()
    kwargs = {
        "recipe": "tiny",
        "word_vectors": root / "vectors.vec",
        "workers": 0,
        "progress": False,
        "max_mismatch": 10.0,  # the speech is longer than the clip's motion: both cropped
    }
    first = preprocess(root, tmp_path / "cache", transcribe="pocketsphinx", **kwargs)
    made = tmp_path / "cache" / "transcripts" / "trn" / "trn_synthetic_000.tsv"
    assert first.transcribed and made.is_file() and len(read_transcript(made)) >= 10
    assert first.written == 3 and first.no_transcript is None, first
    # A later run, asked or not, uses the transcripts kept and rebuilds nothing.
    again = preprocess(root, tmp_path / "cache", **kwargs)
    assert again.up_to_date == 3 and again.no_transcript is None, again
    run = cospeech(
        "preprocess",
        "--data",
        root,
        "--out",
        tmp_path / "cache2",
        "--recipe",
        "tiny",
        "--word-vectors",
        root / "vectors.vec",
        "--workers",
        "0",
        "--quiet",
        "--transcribe",
        "--max-mismatch",
        "10",
    )
    assert run.returncode == 0 and "transcribed into" in run.stdout, run.stderr
