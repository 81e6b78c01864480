"""Pronunciations for words a dictionary lacks: numbers read out, compounds, spelling rules.

An aligner must know how a word sounds to place it. CMUdict (PocketSphinx's dictionary) has
134,000 English words but no digits, few names and no new coinages. No maintained
letter-to-sound package ships with a model that installs offline (g2p_en needs NLTK data
downloaded at run time), so a small rule set stands in: good enough to find where a word lies
between its neighbours, and every word placed this way is reported.
"""

from __future__ import annotations

import re
from collections.abc import Callable

__all__ = ["guess_pronunciation", "number_words"]

_ONES = [
    "zero",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
    "seven",
    "eight",
    "nine",
    "ten",
    "eleven",
    "twelve",
    "thirteen",
    "fourteen",
    "fifteen",
    "sixteen",
    "seventeen",
    "eighteen",
    "nineteen",
]
_TENS = ["_", "_", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety"]


def _below_thousand(n: int) -> list[str]:
    words: list[str] = []
    if n >= 100:
        words += [_ONES[n // 100], "hundred"]
        n %= 100
        if n == 0:
            return words
    if n < 20:
        return [*words, _ONES[n]]
    return [*words, _TENS[n // 10], *([_ONES[n % 10]] if n % 10 else [])]


def number_words(token: str) -> list[str] | None:
    """The words a number is read as (``"42"`` -> ``["forty", "two"]``), or None if not one.

    Whole numbers below a billion; four-digit numbers from 1100 to 1999 and 2010 to 2099 are
    read as years (``"1984"`` -> ``nineteen eighty four``), as speakers mostly do.
    """
    if not token.isdigit() or len(token) > 9:
        return None
    n = int(token)
    if len(token) == 4 and (1100 <= n <= 1999 or 2010 <= n <= 2099):
        head, tail = divmod(n, 100)
        return _below_thousand(head) + (["hundred"] if tail == 0 else _year_tail(tail))
    if n < 1000:
        return _below_thousand(n)
    words: list[str] = []
    for value, name in ((1_000_000, "million"), (1000, "thousand"), (1, "")):
        part, n = divmod(n, value)
        if part:
            words += _below_thousand(part) + ([name] if name else [])
    return words


def _year_tail(tail: int) -> list[str]:
    return ["oh", _ONES[tail]] if tail < 10 else _below_thousand(tail)


# Letter groups to ARPAbet phones, longest first; a rough English reading of the spelling.
_GROUPS = {
    "tch": "CH", "sch": "S K", "igh": "AY", "ough": "AO", "augh": "AO", "tion": "SH AH N",
    "sion": "ZH AH N", "ch": "CH", "sh": "SH", "th": "TH", "ph": "F", "wh": "W", "ng": "NG",
    "ck": "K", "qu": "K W", "kn": "N", "wr": "R", "gh": "G", "ee": "IY", "ea": "IY",
    "oo": "UW", "ou": "AW", "ow": "OW", "ai": "EY", "ay": "EY", "oi": "OY", "oy": "OY",
    "au": "AO", "aw": "AO", "ie": "IY", "ei": "EY", "ey": "EY", "ue": "UW", "ew": "UW",
    "oa": "OW", "er": "ER", "ir": "ER", "ur": "ER", "ar": "AA R", "or": "AO R",
    "a": "AE", "e": "EH", "i": "IH", "o": "AA", "u": "AH", "b": "B", "d": "D", "f": "F",
    "g": "G", "h": "HH", "j": "JH", "k": "K", "l": "L", "m": "M", "n": "N", "p": "P",
    "r": "R", "s": "S", "t": "T", "v": "V", "w": "W", "x": "K S", "z": "Z",
}  # fmt: skip
_LONGEST = max(map(len, _GROUPS))


def _spelled(word: str) -> str:
    """Phones from spelling rules (``"zorblat"`` -> ``Z AO R B L AE T``)."""
    w = re.sub(r"(.)\1+", r"\1", word.lower())  # doubled letters sound once
    if len(w) > 3 and w.endswith("e") and w[-2] not in "aeiouy":
        w = w[:-1]  # a silent final e
    phones: list[str] = []
    i = 0
    while i < len(w):
        c = w[i]
        if c == "c":
            phones.append("S" if w[i + 1 : i + 2] in ("e", "i", "y") else "K")
            i += 1
            continue
        if c == "y":
            phones.append("Y" if i == 0 else "IY" if i == len(w) - 1 else "IH")
            i += 1
            continue
        for size in range(_LONGEST, 0, -1):
            group = _GROUPS.get(w[i : i + size])
            if group is not None:
                phones.append(group)
                i += size
                break
        else:
            i += 1  # a letter of no rule (an accent, a digit): silent
    return " ".join(phones)


def guess_pronunciation(word: str, lookup: Callable[[str], str | None]) -> str | None:
    """Phones for a word the dictionary lacks: two dictionary words joined, else spelling rules.

    Args:
        word: The lowercase word.
        lookup: The dictionary: a word's phones, or None.

    Returns:
        Space-separated ARPAbet phones, or None when the word has no letters to read.
    """
    for cut in range(len(word) - 2, 1, -1):  # the longest first part first: "gesturebased"
        head, tail = lookup(word[:cut]), lookup(word[cut:])
        if head and tail and cut >= 3 and len(word) - cut >= 3:
            return f"{head} {tail}"
    phones = _spelled(word)
    return phones or None
