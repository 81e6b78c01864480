import numpy as np
import pytest

from cospeech.motion.numbers import parse_numbers, token_bounds


def parse(text: str):
    buf = np.frombuffer(text.encode(), dtype=np.uint8)
    return parse_numbers(buf, *token_bounds(buf))


@pytest.mark.parametrize(
    "tokens",
    [
        ["1", "-2", "+3", "0", "-0", "007"],
        ["1.5", "-.5", "+.25", "5.", "-0.000000", "123456.789012"],
        ["1e3", "1.5E-7", "-2.5e+10", "3e0", "-0.1e-5"] + ["1.0"] * 200,
        [
            "0.1",
            "0.30000000000000004",
            "9007199254740993",
            "1.7976931348623157",
            "12345678901234567.8",
        ],
        ["9223372036854775808", "0.00000000000000000000001"] + ["2.0"] * 100,
    ],
    ids=["integers", "decimals", "exponents", "long", "beyond_int64"],
)
def test_matches_python_float(tokens):
    got = parse(" \t".join(tokens) + "\r\n")
    expected = np.array([float(t) for t in tokens])
    assert got is not None
    np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(np.signbit(got), np.signbit(expected))


@pytest.mark.parametrize("text", ["1 2 x", "1 - 2", "1.2.3 4", "1e 2", "nan 1", "1-2 3", "1e5x 2"])
def test_not_plain_numbers_give_none(text):
    got = parse(text)
    assert got is None or (text.startswith("nan") and np.isnan(got[0]))


def test_exponents_stay_on_the_fast_path_special_values_do_not():
    assert parse(" ".join(["1e-5"] * 100)) is not None
    assert parse(" ".join(["nan"] * 100)) is None
