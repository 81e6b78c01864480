"""Word timings from speech: accuracy and speed of each backend that runs here.

A corpus is a folder of recordings, one folder each with ``audio.wav``, ``words.tsv`` (the
published word alignment: start, end, word) and ``transcript.txt`` (the words as text); TIMIT's
sample and other aligner test sets, gathered as the docs say. Without one, speech espeak-ng
speaks word by word at known times stands in (a smoke run, not a measurement).

    python benchmarks/bench_transcribe.py CORPUS [--limit N]

Prints, for forced alignment: the median word-onset error, the share within 100 ms and the
real-time factor, against a baseline measured in the same run (the words spread over the
speech in proportion to their letters, what a transcript without times gives); the share of
words placed with the recording's own text and with another recording's; for transcription:
the word error rate, the onset error of the words matched, and the real-time factor; and how
the preset's text features (word vectors, silence flag) differ from the published transcript's.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cospeech.data.clip import load_audio
from cospeech.data.transcript import Word, read_transcript
from cospeech.features.text import TranscriptExtractor
from cospeech.transcribe import PocketSphinx, text_tokens, transcribe_audio

FPS = 30.0


def items(corpus: Path | None, limit: int | None) -> list[tuple[str, np.ndarray, list[Word], str]]:
    """``(name, 16 kHz audio, reference words, text)`` of each recording."""
    if corpus is None:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
        from tests.transcribe.speech import spoken_words

        sentences = [
            "the weather is lovely today and we are going to the park",
            "she told me that the meeting had been moved to thursday afternoon",
            "gestures help listeners follow what a speaker is saying",
        ]
        out = []
        for k, sentence in enumerate(sentences):
            audio, truth = spoken_words(sentence.split(), seed=k)
            out.append((f"espeak_{k}", audio, truth, sentence))
        return out
    found = []
    for folder in sorted(p for p in corpus.iterdir() if (p / "audio.wav").is_file())[:limit]:
        audio, _ = load_audio(folder / "audio.wav", 16000)
        words = read_transcript(folder / "words.tsv")
        found.append((folder.name, audio, words, (folder / "transcript.txt").read_text()))
    return found


def edit_pairs(ref: list[str], hyp: list[str]) -> tuple[int, list[tuple[int, int]]]:
    """Levenshtein distance of two word lists, and the index pairs of equal words it keeps."""
    n, m = len(ref), len(hyp)
    d = np.zeros((n + 1, m + 1), dtype=np.int32)
    d[:, 0], d[0, :] = np.arange(n + 1), np.arange(m + 1)
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            d[i, j] = min(
                d[i - 1, j] + 1, d[i, j - 1] + 1, d[i - 1, j - 1] + (ref[i - 1] != hyp[j - 1])
            )
    pairs, i, j = [], n, m
    while i > 0 and j > 0:
        if d[i, j] == d[i - 1, j - 1] + (ref[i - 1] != hyp[j - 1]):
            if ref[i - 1] == hyp[j - 1]:
                pairs.append((i - 1, j - 1))
            i, j = i - 1, j - 1
        elif d[i, j] == d[i - 1, j] + 1:
            i -= 1
        else:
            j -= 1
    return int(d[n, m]), pairs[::-1]


def spread(text: str, words: list[Word]) -> list[Word]:
    """The baseline: the text's words over the reference's speech span, by their letters."""
    tokens = text_tokens(text)
    start, end = words[0].start, words[-1].end
    sizes = np.array([len(t) + 1 for t in tokens], dtype=float)
    edges = start + (end - start) * np.concatenate([[0], np.cumsum(sizes)]) / sizes.sum()
    return [Word(a, b, t) for a, b, t in zip(edges[:-1], edges[1:], tokens, strict=True)]


def onsets(placed: list[Word], reference: list[Word]) -> list[float]:
    """Onset errors of the placed words matched (in order, by spelling) to the reference."""
    _, pairs = edit_pairs([w.text.lower() for w in reference], [w.text.lower() for w in placed])
    return [abs(reference[i].start - placed[j].start) for i, j in pairs]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpus", nargs="?", type=Path)
    parser.add_argument("--limit", type=int)
    args = parser.parse_args()
    data = items(args.corpus, args.limit)
    seconds = sum(len(a) / 16000 for _, a, _, _ in data)
    n_words = sum(len(w) for _, _, w, _ in data)
    print(f"{len(data)} recordings, {seconds:.1f} s, {n_words} reference words")
    sphinx = PocketSphinx()
    transcribe_audio(data[0][1], sphinx)  # the models loaded before the clock starts
    transcribe_audio(data[0][1], sphinx, data[0][3])

    aligned, base, t_align, placed_own, placed_other, n_tokens = [], [], 0.0, 0, 0, 0
    heard, t_heard, errors, ref_count, heard_onsets = [], 0.0, 0, 0, []
    for k, (_, audio, words, text) in enumerate(tqdm(data, desc="recordings", unit="rec")):
        t = time.perf_counter()
        result = transcribe_audio(audio, sphinx, text)
        t_align += time.perf_counter() - t
        aligned.append(result.words)
        base += onsets(spread(text, words), words)
        placed_own += len(result.words)
        n_tokens += len(text_tokens(text))
        other = data[(k + len(data) // 2) % len(data)][3] if len(data) > 1 else "a b"
        placed_other += len(transcribe_audio(audio, sphinx, other).words) / max(
            len(text_tokens(other)), 1
        )
        t = time.perf_counter()
        got = transcribe_audio(audio, sphinx)
        t_heard += time.perf_counter() - t
        heard.append(got.words)
        wrong, pairs = edit_pairs(
            [w.text.lower() for w in words], [w.text.lower() for w in got.words]
        )
        errors += wrong
        ref_count += len(words)
        heard_onsets += [abs(words[i].start - got.words[j].start) for i, j in pairs]
    own = np.array([e for (_, _, w, _), a in zip(data, aligned, strict=True) for e in onsets(a, w)])
    base_errors, heard_onsets = np.array(base), np.array(heard_onsets)
    ms = 1000 * np.median(own)
    base_ms = 1000 * np.median(base_errors)
    print("\nforced alignment (pocketsphinx, the recording's own text)")
    print(f"  median onset error  {ms:6.1f} ms   baseline (spread by letters) {base_ms:6.1f} ms")
    print(f"  ratio to baseline   {ms / base_ms:6.2f}")
    within, base_within = np.mean(own <= 0.1), np.mean(base_errors <= 0.1)
    print(f"  within 100 ms       {within:6.1%}   baseline {base_within:.1%}")
    print(f"  words placed        {placed_own / n_tokens:6.1%}   own text")
    print(f"                      {placed_other / len(data):6.1%}   another recording's text")
    print(f"  real-time factor    {t_align / seconds:6.3f}")
    print("\ntranscription (pocketsphinx, the wheel's US English model)")
    print(f"  word error rate     {errors / ref_count:6.1%}")
    print(f"  words matched       {len(heard_onsets)} of {ref_count}")
    print(f"  their onset error   {1000 * np.median(heard_onsets):6.1f} ms median")
    print(f"                      {np.mean(heard_onsets <= 0.1):6.1%}   within 100 ms")
    print(f"  real-time factor    {t_heard / seconds:6.3f}")

    # The preset's text features: 300-d word vectors (any: frames with the same word get the
    # same vector), a laughter flag and a silence flag, at 30 fps.
    vocab = sorted(
        {w.text.lower() for _, _, ws, _ in data for w in ws}
        | {w.text.lower() for ws in heard + aligned for w in ws}
    )
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as folder:
        vec = Path(folder) / "random.vec"
        lines = [f"{len(vocab)} 300"] + [
            f"{w} " + " ".join(f"{x:.4f}" for x in rng.standard_normal(300)) for w in vocab
        ]
        vec.write_text("\n".join(lines) + "\n", encoding="utf-8")
        extractor = TranscriptExtractor(word_vectors=vec)
        for label, made in (("aligned", aligned), ("transcribed", heard)):
            agree, cosine = [], []
            for (_, audio, words, _), mine in zip(data, made, strict=True):
                n = int(len(audio) / 16000 * FPS)
                ref = extractor.features([Word(w.start, w.end, w.text.lower()) for w in words], n)
                got = extractor.features([Word(w.start, w.end, w.text.lower()) for w in mine], n)
                agree.append(np.mean(ref[:, -1] == got[:, -1]))
                speech = ref[:, -1] == 0
                a, b = ref[speech, :300], got[speech, :300]
                norms = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
                cosine += list(np.where(norms > 0, (a * b).sum(1) / np.maximum(norms, 1e-9), 0.0))
            print(f"\npreset text features, {label} vs the published transcript")
            print(f"  silence flag agrees on {np.mean(agree):.1%} of frames")
            same = np.mean(np.array(cosine) > 0.999)
            print(f"  word vector the same on {same:.1%} of speech frames")
            print(f"  mean cosine of the word vectors {np.mean(cosine):.3f}")


if __name__ == "__main__":
    main()
