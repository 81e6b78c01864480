"""PocketSphinx: offline English transcription and forced alignment, its model in its wheel.

``pip install cospeech[sphinx]`` brings PocketSphinx 5 with CMU's US English acoustic model, a
trigram language model and CMUdict: nothing to download, about 40 MB. Recognition is that of a
small 2010s model (its word error rate on read speech is measured in the docs); forced
alignment of a known text is its strength: the text becomes a linear grammar (each word, then
an optional pause) and Viterbi places it, at well under a tenth of real time.
"""

from __future__ import annotations

import itertools
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cospeech.data.transcript import Word
from cospeech.errors import ConfigError
from cospeech.transcribe.base import TRANSCRIBERS, Transcriber, Transcription, text_tokens
from cospeech.transcribe.pronounce import guess_pronunciation, number_words

__all__ = ["PocketSphinx"]

#: PocketSphinx's frames: 10 ms.
FRAME_RATE = 100
#: Longest piece decoded at once when transcribing (cut at the quietest moment near it): the
#: search's memory grows with an utterance's length.
PIECE_SECONDS = 20.0
# Per frame, how much worse (natural log) the acoustic score of a word and its two neighbours
# on each side may be than a free phone loop's over the same frames before the word is taken
# not to be in the audio. On 174 recordings with their own text (TIMIT and others, the docs'
# measurements), 0.6% of words trail by more; with another recording's text, 89%. Synthetic
# speech (espeak-ng) trails by 2-7 with its own text: it sounds like no recording the model
# learnt from, so the check is for recorded speech (``misfit=None`` turns it off).
MISFIT_PER_FRAME = 3.5
# The share of a text's words a recogniser biased to them must hear, in order, when no single
# path through the whole text fits the audio, for the text to be taken as this recording's.
MIN_HEARD = 0.4
MISFIT_SPAN = 2

_ALTERNATIVE = re.compile(r"\(\d+\)$")


def _is_filler(word: str) -> bool:
    return word.startswith(("<", "[", "+")) or word == "SIL"


def _pcm(audio: NDArray[np.float32]) -> bytes:
    return (np.clip(audio, -1.0, 1.0) * 32767.0).astype("<i2").tobytes()


def _log(probability: float) -> float:
    return math.log(probability) if probability > 0 else -math.inf


def quiet_cuts(audio: NDArray[np.float32], rate: int, piece: float = PIECE_SECONDS) -> list[int]:
    """Sample indices cutting ``audio`` into pieces of at most about ``piece`` s.

    Each cut is at the quietest 10 ms within the last quarter of its piece (a pause, where
    there is one).
    """
    hop = rate // FRAME_RATE
    frames = len(audio) // hop
    energy = np.square(audio[: frames * hop].astype(np.float64)).reshape(frames, hop).sum(1)
    size = int(piece * FRAME_RATE)
    cuts, start = [0], 0
    while frames - start > size:
        low = start + size * 3 // 4
        cut = low + int(np.argmin(energy[low : start + size]))
        cuts.append(cut * hop)
        start = cut
    return [*cuts, len(audio)]


@TRANSCRIBERS.register("pocketsphinx")
class PocketSphinx(Transcriber):
    """PocketSphinx 5 (CMU Sphinx): transcription with its language model, forced alignment.

    Args:
        model: The acoustic model folder; None for the US English one in the wheel.
        dictionary: A pronunciation dictionary (CMUdict format); None for the wheel's.
        language_model: A language model (ARPA or binary) for transcription; None for the
            wheel's US English trigram model.
        misfit: Alignment: words whose sound trails a free phone loop's by more than this a
            frame (natural log, over the word and two neighbours each side) are left out as not
            in the audio; None places every word the search places (synthetic speech).
    """

    def __init__(
        self,
        model: str | None = None,
        dictionary: str | None = None,
        language_model: str | None = None,
        misfit: float | None = MISFIT_PER_FRAME,
    ) -> None:
        self.model = model
        self.dictionary = dictionary
        self.language_model = language_model
        self.misfit = misfit
        self._decoders: dict[str, Any] = {}
        self._guessed: set[str] = set()  # words added to the dictionary with a guess

    # -- the decoders, built on first use -------------------------------------------------------
    def _files(self) -> dict[str, str]:
        try:
            import pocketsphinx
        except ImportError:
            raise ConfigError(
                "the pocketsphinx backend needs PocketSphinx: pip install 'cospeech[sphinx]'"
            ) from None
        root = Path(pocketsphinx.get_model_path()) / "en-us"
        files = {
            "hmm": self.model or str(root / "en-us"),
            "dict": self.dictionary or str(root / "cmudict-en-us.dict"),
            "lm": self.language_model or str(root / "en-us.lm.bin"),
            "phones": str(root / "en-us-phone.lm.bin"),
        }
        for key, name in (("hmm", "model"), ("dict", "dictionary"), ("lm", "language_model")):
            if not Path(files[key]).exists():
                raise ConfigError(f"pocketsphinx {name} {files[key]}: no such file or folder")
        return files

    def _decoder(self, kind: str) -> Any:
        """``"lm"``: transcription; ``"align"``: alignment; ``"phones"``: a free phone loop.

        Built on first use, reset on every use.
        """
        if kind not in self._decoders:
            from pocketsphinx import Decoder

            files = self._files()
            common = {"hmm": files["hmm"], "samprate": self.sample_rate, "loglevel": "FATAL"}
            try:
                if kind == "lm":
                    decoder = Decoder(dict=files["dict"], lm=files["lm"], **common)
                elif kind == "phones":
                    decoder = Decoder(allphone=files["phones"], lm=None, **common)
                else:
                    decoder = Decoder(dict=files["dict"], lm=None, **common)
            except (RuntimeError, ValueError) as exc:  # PocketSphinx says only "Failed to ..."
                raise ConfigError(
                    f"pocketsphinx cannot load its model from {files['hmm']} (dictionary "
                    f"{files['dict']}): {exc}; expected an acoustic model folder (mdef, means, "
                    "variances, ...) such as the wheel's en-us"
                ) from None
            self._decoders[kind] = decoder
        decoder = self._decoders[kind]
        # Its cepstral mean adapts as it hears audio; reset, a recording's words do not depend
        # on the recordings heard before it.
        decoder.reinit_feat()
        return decoder

    # -- transcription ---------------------------------------------------------------------------
    def transcribe(self, audio: NDArray[np.float32]) -> Transcription:
        """The words recognised, piece by piece (pieces cut at pauses, at most 20 s each)."""
        heard = self._heard(self._decoder("lm"), audio)
        words = [Word(start, end, word) for word, start, end, _, _ in heard]
        confidence = [probability for *_, probability, _ in heard]
        return Transcription(words, len(audio) / self.sample_rate, self.name, confidence=confidence)

    @staticmethod
    def _heard(
        decoder: Any, audio: NDArray[np.float32]
    ) -> list[tuple[str, float, float, float, float]]:
        """``(word, start, end, posterior, log acoustic score)`` of each word the search hears.

        The audio is decoded in pieces cut at pauses (:func:`quiet_cuts`).
        """
        heard = []
        cuts = quiet_cuts(audio, PocketSphinx.sample_rate)
        for start, end in itertools.pairwise(cuts):
            offset = start / PocketSphinx.sample_rate
            decoder.start_utt()
            decoder.process_raw(_pcm(audio[start:end]), full_utt=True)
            decoder.end_utt()
            if decoder.hyp() is None:
                continue
            heard += [
                (
                    _ALTERNATIVE.sub("", seg.word),
                    offset + seg.start_frame / FRAME_RATE,
                    offset + (seg.end_frame + 1) / FRAME_RATE,
                    float(seg.prob),
                    _log(seg.ascore),
                )
                for seg in decoder.seg()
                if not _is_filler(seg.word)
            ]
        return heard

    # -- alignment -------------------------------------------------------------------------------
    def align(self, audio: NDArray[np.float32], text: str) -> Transcription:
        """The words of ``text`` placed on the audio.

        Words missing from the dictionary are read as numbers, as two dictionary words, or by
        spelling rules (reported in ``notes``); words with nothing to pronounce, and words
        whose sound is far from the audio where they were placed (a text that does not match),
        end up in ``unaligned``.
        """
        decoder = self._decoder("align")
        tokens = text_tokens(text)
        duration = len(audio) / self.sample_rate
        entries: list[str] = []  # the grammar's words, in order
        owner: list[int] = []  # the token each entry belongs to
        guessed: list[str] = []
        unpronounceable: list[str] = []
        for k, token in enumerate(tokens):
            pieces = number_words(token) or [token.lower()]
            known: list[str] = []
            for piece in pieces:
                if piece in self._guessed:
                    guessed.append(token)
                elif decoder.lookup_word(piece) is None:
                    phones = guess_pronunciation(piece, decoder.lookup_word)
                    if phones is None:
                        known = []
                        break
                    decoder.add_word(piece, phones, True)  # kept for later texts
                    self._guessed.add(piece)
                    guessed.append(token)
                known.append(piece)
            if not known:
                unpronounceable.append(token)
            entries += known
            owner += [k] * len(known)
        result = Transcription([], duration, self.name)
        if guessed:
            result.notes.append(
                f"{len(guessed)} word(s) not in the dictionary, placed with a pronunciation "
                f"guessed from their spelling: {_listed(guessed)}"
            )
        if unpronounceable:
            result.notes.append(
                f"{len(unpronounceable)} word(s) with no pronunciation known or guessable "
                f"(not English letters): {_listed(unpronounceable)}"
            )
        if not entries:
            result.unaligned = list(tokens)
            return result
        whole = self._aligned(decoder, audio, entries)
        # Extra or missing words: the text's words recognised, the runs between them aligned.
        segments = self._anchored(decoder, audio, entries) if whole is None else list(whole)
        timed = [j for j, seg in enumerate(segments) if seg is not None]
        if not timed:
            result.unaligned = list(tokens)
            result.notes.append(
                "the text could not be placed on the audio at all (is it this recording's?)"
            )
            return result
        misfit = self._misfits(audio, [seg for seg in segments if seg is not None])
        bad_tokens = {owner[timed[i]] for i in misfit}
        if len(bad_tokens) > len(tokens) / 2:
            result.unaligned = list(tokens)
            result.notes.append(
                f"the text does not match the audio: {len(bad_tokens)} of its {len(tokens)} "
                "words do not sound like the audio where they fall; nothing was placed"
            )
            return result
        spans: dict[int, list[tuple[float, float, float] | None]] = {}
        for j, seg in enumerate(segments):
            spans.setdefault(owner[j], []).append(seg)
        missed = []
        for k, token in enumerate(tokens):
            mine = spans.get(k, [])
            first, last = (mine[0], mine[-1]) if mine else (None, None)
            if first is None or last is None or None in mine or k in bad_tokens:
                result.unaligned.append(token)
                if mine and k not in bad_tokens:
                    missed.append(token)
            else:
                result.words.append(Word(first[0], last[1], token))
        if bad_tokens:
            result.notes.append(
                f"{len(bad_tokens)} word(s) do not sound like the audio where they fall and "
                f"were left out: {_listed([tokens[k] for k in sorted(bad_tokens)])}"
            )
        if missed:
            result.notes.append(
                f"{len(missed)} word(s) of the text were not found in the audio (not said, or "
                f"said where other words are not in the text): {_listed(missed)}"
            )
        return result

    def _anchored(
        self, decoder: Any, audio: NDArray[np.float32], entries: list[str]
    ) -> list[tuple[float, float, float] | None]:
        """Entries placed where a recogniser biased to the text's words hears them, in order.

        The runs between two such anchors are force-aligned on the audio between them; None
        for an entry found nowhere.

        For texts with words the audio lacks, or audio with speech the text lacks, where one
        grammar over the whole recording finds no path.
        """
        from pocketsphinx.lm import ArpaBoLM

        heard = self._recognised(audio, ArpaBoLM(text=" ".join(entries), add_start=True))
        found: list[tuple[float, float, float] | None] = [None] * len(entries)
        anchors = _matched([w for w, *_ in heard], entries)
        if len(anchors) < MIN_HEARD * len(entries):  # heard words of the text, not the text
            return found
        for i, j in anchors:
            found[j] = heard[i][1:]
        # The runs between anchors, each aligned on its own span of audio.
        j = 0
        while j < len(entries):
            if found[j] is not None:
                j += 1
                continue
            end = j
            while end < len(entries) and found[end] is None:
                end += 1
            before = found[j - 1] if j > 0 else None
            after = found[end] if end < len(entries) else None
            left = 0.0 if before is None else before[1]
            right = len(audio) / self.sample_rate if after is None else after[0]
            a, b = round(left * self.sample_rate), round(right * self.sample_rate)
            if (b - a) / self.sample_rate >= 0.1 * (end - j):
                run = self._aligned(decoder, audio[a:b], entries[j:end])
                for k, seg in enumerate(run or ()):
                    found[j + k] = (
                        seg[0] + a / self.sample_rate,
                        seg[1] + a / self.sample_rate,
                        seg[2],
                    )
            j = end
        return found

    def _recognised(
        self, audio: NDArray[np.float32], model: Any
    ) -> list[tuple[str, float, float, float]]:
        """``(word, start, end, log acoustic score)`` heard with the language model ``model``."""
        import tempfile

        decoder = self._decoder("lm")
        model.compute()
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "text.arpa"
            model.write_file(str(path))
            decoder.add_lm_file("text", str(path))
        previous = decoder.current_search()
        decoder.activate_search("text")
        try:
            heard = [
                (w, start, end, score) for w, start, end, _, score in self._heard(decoder, audio)
            ]
        finally:
            decoder.activate_search(previous)
            decoder.remove_search("text")
        return heard

    def _aligned(
        self, decoder: Any, audio: NDArray[np.float32], entries: list[str]
    ) -> list[tuple[float, float, float]] | None:
        """``(start, end, log acoustic score)`` of each entry, or None when the search fails."""
        try:
            decoder.set_align_text(" ".join(entries))
            decoder.start_utt()
            decoder.process_raw(_pcm(audio), full_utt=True)
            decoder.end_utt()
        except RuntimeError:
            return None
        if decoder.hyp() is None:
            return None
        found = [
            (s.start_frame / FRAME_RATE, (s.end_frame + 1) / FRAME_RATE, _log(s.ascore))
            for s in decoder.seg()
            if not _is_filler(s.word)
        ]
        return found if len(found) == len(entries) else None

    def _misfits(
        self, audio: NDArray[np.float32], segments: list[tuple[float, float, float]]
    ) -> list[int]:
        """Entries whose acoustic score trails a free phone loop's: other sounds were there.

        By more than :attr:`misfit` a frame, over the word and :data:`MISFIT_SPAN` neighbours
        on each side; none when the check is off.
        """
        if self.misfit is None:
            return []
        decoder = self._decoder("phones")
        decoder.start_utt()
        decoder.process_raw(_pcm(audio), full_utt=True)
        decoder.end_utt()
        frames = math.ceil(len(audio) / self.sample_rate * FRAME_RATE) + 1
        loop = np.zeros(frames)
        for s in decoder.seg():
            n = s.end_frame + 1 - s.start_frame
            if n > 0:
                loop[s.start_frame : s.end_frame + 1] = _log(s.ascore) / n
        cumulative = np.concatenate([[0.0], np.cumsum(loop)])
        deficit = np.zeros(len(segments))
        length = np.zeros(len(segments))
        for j, (start, end, score) in enumerate(segments):
            a, b = round(start * FRAME_RATE), min(round(end * FRAME_RATE), frames)
            # An underflowed score (a word of seconds) counts as a poor fit.
            trail = cumulative[b] - cumulative[a] - score
            deficit[j], length[j] = (trail if math.isfinite(trail) else 1e4), max(b - a, 1)
        bad = []
        for j in range(len(segments)):
            near = slice(max(0, j - MISFIT_SPAN), j + MISFIT_SPAN + 1)
            if deficit[near].sum() / length[near].sum() > self.misfit:
                bad.append(j)
        return bad


def _matched(heard: list[str], entries: list[str]) -> list[tuple[int, int]]:
    """Index pairs of equal words in a longest common subsequence of the two lists."""
    n, m = len(heard), len(entries)
    table = np.zeros((n + 1, m + 1), dtype=np.int32)
    for i in range(n - 1, -1, -1):
        for j in range(m - 1, -1, -1):
            table[i, j] = (
                table[i + 1, j + 1] + 1
                if heard[i] == entries[j]
                else max(table[i + 1, j], table[i, j + 1])
            )
    pairs, i, j = [], 0, 0
    while i < n and j < m:
        if heard[i] == entries[j]:
            pairs.append((i, j))
            i, j = i + 1, j + 1
        elif table[i + 1, j] >= table[i, j + 1]:
            i += 1
        else:
            j += 1
    return pairs


def _listed(words: list[str], most: int = 8) -> str:
    shown = ", ".join(repr(w) for w in words[:most])
    return shown + (f" and {len(words) - most} more" if len(words) > most else "")
