"""Speech made in the test: words spoken one at a time by espeak-ng, placed at known times."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

from cospeech.data.transcript import Word

RATE = 16000


def espeak() -> str:
    found = shutil.which("espeak-ng")
    if found is None:
        pytest.skip("espeak-ng is not installed (.ci/run installs it: apt-get install espeak-ng)")
    return found


def spoken_words(
    words: list[str], gap: float = 0.25, lead: float = 0.5, seed: int = 0
) -> tuple[np.ndarray, list[Word]]:
    """Each word synthesised alone, trimmed, then laid out with pauses: audio and true times."""
    import librosa

    program = espeak()
    rng = np.random.default_rng(seed)
    pieces = [np.zeros(int(lead * RATE), np.float32)]
    truth, t = [], lead
    with tempfile.TemporaryDirectory() as folder:
        for k, word in enumerate(words):
            path = Path(folder) / f"{k}.wav"
            subprocess.run([program, "-v", "en-us", "-s", "150", "-w", str(path), word], check=True)
            audio, _ = librosa.load(path, sr=RATE)
            audio, _ = librosa.effects.trim(audio, top_db=35)
            truth.append(Word(t, t + len(audio) / RATE, word))
            pause = np.zeros(int(gap * RATE * rng.uniform(0.6, 1.4)), np.float32)
            pieces += [audio.astype(np.float32), pause]
            t += (len(audio) + len(pause)) / RATE
    pieces.append(np.zeros(int(lead * RATE), np.float32))
    audio = np.concatenate(pieces)
    audio += rng.standard_normal(len(audio)).astype(np.float32) * 1e-3  # a room's hiss
    return audio, truth


def write_wav(path: Path, audio: np.ndarray, rate: int = RATE) -> Path:
    import soundfile

    soundfile.write(str(path), audio, rate, subtype="PCM_16")
    return path
