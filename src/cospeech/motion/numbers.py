"""Fast, exact parsing of whitespace-separated decimal numbers (the frame block of a BVH file).

numpy's text parser parses integers several times faster than floats
(``benchmarks/bench_bvh.py``). So each value ``[+-]digits[.digits][e[+-]digits]`` is split into its
digits, read as one int64 ``M``, and a power-of-ten scale ``q``, and computed as ``M / 10**q``
(or ``M * 10**-q``). While ``M < 2**53`` and ``|q| <= 22`` both operands are exact doubles and
the one division is correctly rounded, so the result is bit-identical to parsing the text
(Clinger's fast path). Larger ``M`` (16 to 18 digits) are divided in 64-bit-mantissa long double
where the platform has one; only results that land exactly half way between two doubles, where
rounding twice could differ, are parsed one by one, as are the rare values none of this covers
(more than 18 digits, nan, inf). Anything that is not a number makes :func:`parse_numbers`
return None, and the caller's general parser reports it.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["fromstring", "parse_numbers", "token_bounds"]

_POW10 = 10.0 ** np.arange(23)
_POW10_LONG = np.array([10**k for k in range(23)], dtype=np.longdouble)
_LONG_DOUBLE_EXACT = np.finfo(np.longdouble).nmant >= 63
_INT64 = np.iinfo(np.int64)

Bytes = NDArray[np.uint8]
Index = NDArray[np.intp]


def fromstring(text: bytes, dtype: type) -> NDArray[Any] | None:
    """Parses with numpy's C text parser; None when it meets something that is not a number."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return np.fromstring(text, dtype=dtype, sep=" ")
        except (ValueError, DeprecationWarning):
            return None


def token_bounds(buf: Bytes) -> tuple[Index, Index]:
    """``(starts, ends)``: index of the first and of the last byte of every token.

    Separators are exactly the bytes numpy's text parser skips: tab, newline, VT, FF, CR, space.
    """
    space = (buf == 32) | ((buf >= 9) & (buf <= 13))  # comparisons beat a lookup table here
    is_start, is_end = ~space, ~space
    is_start[1:] &= space[:-1]
    is_end[:-1] &= space[1:]
    return np.flatnonzero(is_start), np.flatnonzero(is_end)


def parse_numbers(buf: Bytes, starts: Index, ends: Index) -> NDArray[np.float64] | None:
    """Every token of ``buf`` as float64, exactly as ``float()`` reads it, or None.

    None means some token is not a plain number (or the text is mostly special values); the
    caller's general parser then decides.

    Args:
        buf: The text, as bytes.
        starts: Index of the first byte of every token.
        ends: Index of the last byte of every token.
    """
    n = len(starts)
    if n == 0:
        return np.zeros(0)

    def token_of(positions: Index) -> Index:
        return np.searchsorted(starts, positions, side="right") - 1

    # Exponent markers: at most one per token, with 1-3 digits after an optional sign.
    e_pos = np.flatnonzero((buf | 0x20) == ord("e"))
    e_token = token_of(e_pos)
    odd = np.zeros(n, dtype=bool)
    odd[e_token[1:][np.diff(e_token) == 0]] = True
    e_at = np.full(n, -1)
    e_at[e_token] = e_pos
    mantissa_end = np.where(e_at >= 0, e_at - 1, ends)
    exponent = np.zeros(n, dtype=np.int64)
    if e_pos.size:
        exponent_len = ends[e_token] - e_pos
        after = buf[np.minimum(e_pos + 1, len(buf) - 1)]
        exponent_digits = exponent_len - ((after == 43) | (after == 45))
        odd[e_token[(exponent_digits < 1) | (exponent_digits > 3)]] = True
        parsed = _parse_exponents(buf, e_pos, ends[e_token])
        if parsed is None:
            odd[e_token] = True
        else:
            exponent[e_token] = parsed
    # Decimal points: at most one, in the mantissa.
    is_dot = buf == 46
    dots = np.flatnonzero(is_dot)
    if dots.size == n and np.all(dots >= starts) and np.all(dots <= mantissa_end):
        has_dot = np.ones(n, dtype=bool)  # the usual case: one point per value, no search
        decimals = mantissa_end - dots
    else:
        dot_token = token_of(dots)
        odd[dot_token[1:][np.diff(dot_token) == 0]] = True
        odd[dot_token[dots > mantissa_end[dot_token]]] = True
        has_dot = np.zeros(n, dtype=bool)
        has_dot[dot_token] = True
        decimals = np.zeros(n, dtype=np.intp)
        decimals[dot_token] = mantissa_end[dot_token] - dots
    first = buf[starts]
    signed = (first == 45) | (first == 43)
    odd |= mantissa_end - starts + 1 - signed - has_dot < 1  # no digits: "-", ".", "e5"
    # A sign anywhere but first or right after the marker: numpy would read a lone "-" as 0.
    at_start = np.zeros(len(buf), dtype=bool)
    at_start[starts] = True
    inner = np.flatnonzero(((buf == 45) | (buf == 43)) & ~at_start)
    inner_token = token_of(inner)
    odd[inner_token[inner != e_at[inner_token] + 1]] = True
    # Other stray bytes (letters, nan, inf) need no search: the integer parse fails on them and
    # the caller's general parser takes over.
    scale = decimals - exponent
    odd |= np.abs(scale) >= len(_POW10)
    scale[odd] = 0

    odd_tokens = np.flatnonzero(odd)
    odd_values = None
    work = buf
    if odd_tokens.size or e_pos.size:
        if odd_tokens.size > n // 20:
            return None  # mostly special values or garbage: leave it to the general parser
        if odd_tokens.size:
            texts = [buf[starts[k] : ends[k] + 1].tobytes() for k in odd_tokens.tolist()]
            odd_values = fromstring(b" ".join(texts), np.float64)
            if odd_values is None or odd_values.size != odd_tokens.size:
                return None
        # The integer pass sees a lone 0 for odd values and only the mantissa of the others.
        work = buf.copy()
        kept_e = e_token[~odd[e_token]]
        work[_spans(e_at[kept_e], ends[kept_e])] = 32
        work[_spans(starts[odd_tokens] + 1, ends[odd_tokens])] = 32
        work[starts[odd_tokens]] = 48
        is_dot = work == 46
    ints = fromstring(work[~is_dot].tobytes(), np.int64)
    if ints is None or ints.size != n:
        return None
    values = _scale(ints.astype(np.float64), scale, _POW10)
    wide = np.flatnonzero((ints >= 2**53) | (ints <= -(2**53)))
    if wide.size:
        if not _LONG_DOUBLE_EXACT and wide.size > n // 20:
            return None
        values[wide] = _scale_wide(ints[wide], scale[wide], buf, starts[wide], ends[wide])
    values[(ints == 0) & (first == 45)] = -0.0  # -0.000 is negative zero
    if odd_values is not None:
        values[odd_tokens] = odd_values
    return values


def _spans(first: Index, last: Index) -> Index:
    """Concatenated ``arange(first[k], last[k] + 1)`` over k, without a Python loop."""
    length = np.maximum(last - first + 1, 0)
    offsets = np.repeat(first - (np.cumsum(length) - length), length)
    spans: Index = offsets + np.arange(length.sum())
    return spans


def _parse_exponents(buf: Bytes, e_pos: Index, ends: Index) -> NDArray[np.int64] | None:
    """The integers after each exponent marker."""
    length = np.maximum(ends - e_pos, 0)
    spans = _spans(e_pos + 1, ends)
    # Each exponent's bytes, then one separator.
    out_start = np.cumsum(length + 1) - (length + 1)
    text = np.full(int((length + 1).sum()), 32, dtype=np.uint8)
    text[spans - np.repeat(e_pos + 1 - out_start, length)] = buf[spans]
    exponents = fromstring(text.tobytes(), np.int64)
    if exponents is None or exponents.size != len(e_pos):
        return None
    return exponents


def _scale(mantissa: NDArray[Any], scale: NDArray[np.int64], powers: NDArray[Any]) -> NDArray[Any]:
    """``mantissa / 10**scale``, multiplying for negative scales so the power stays exact."""
    out: NDArray[Any]
    if scale.min() == scale.max():  # a fixed format, as most writers use
        q = int(scale[0])
        out = mantissa / powers[q] if q >= 0 else mantissa * powers[-q]
    elif scale.min() >= 0:
        out = mantissa / powers[scale]
    else:
        power = powers[np.abs(scale)]
        out = np.asarray(np.where(scale >= 0, mantissa / power, mantissa * power))
    return out


def _scale_wide(
    ints: NDArray[np.int64], scale: NDArray[np.int64], buf: Bytes, starts: Index, ends: Index
) -> NDArray[np.float64]:
    """Correctly rounded values for mantissas of 2**53 and more."""

    def one_by_one(which: Index) -> list[float]:
        return [float(buf[starts[k] : ends[k] + 1].tobytes()) for k in which.tolist()]

    if not _LONG_DOUBLE_EXACT:
        return np.array(one_by_one(np.arange(len(ints))), dtype=np.float64)
    wide = _scale(ints.astype(np.longdouble), scale, _POW10_LONG)
    values = wide.astype(np.float64)
    # One rounding to 64 bits, then one to 53: only a result exactly half way between two
    # doubles can round differently from the decimal itself. numpy saturates integers beyond
    # int64 at its limits.
    toward = np.nextafter(values, np.where(wide > values, np.inf, -np.inf))
    midpoint = (values.astype(np.longdouble) + toward.astype(np.longdouble)) * 0.5
    redo = np.flatnonzero(
        ((wide != values) & (wide == midpoint)) | (ints == _INT64.max) | (ints == _INT64.min)
    )
    values[redo] = one_by_one(redo)
    return values
