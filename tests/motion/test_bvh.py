import contextlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cospeech.errors import BVHError
from cospeech.motion import (
    format_bvh,
    genea_skeleton,
    parse_bvh,
    read_bvh,
    smooth_random_motion,
    write_bvh,
)

from .bvh_text import bvh_text

SIX_ZXY = ["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"]

CHANNEL_VARIANTS = {
    "genea_six_everywhere": [SIX_ZXY, SIX_ZXY, SIX_ZXY, SIX_ZXY],
    "root_six_then_zyx": [SIX_ZXY, ["Zrotation", "Yrotation", "Xrotation"]] * 2,
    "xrotation_first": [
        ["Xrotation", "Yrotation", "Zrotation", "Xposition", "Yposition", "Zposition"],
        ["Xrotation", "Zrotation", "Yrotation"],
        ["Yrotation", "Xrotation", "Zrotation"],
        ["Xposition", "Yposition", "Zposition", "Yrotation", "Zrotation", "Xrotation"],
    ],
    "no_channels_and_partial": [SIX_ZXY, [], ["Zrotation"], ["Yposition", "Xrotation"]],
}


def chain(channels: list[list[str]], names=("Hips", "Spine", "mixamorig:Neck.1", "Left Hand")):
    joints = [(names[0], -1, (0.0, 90.5, 0.0), channels[0])]
    joints += [(names[k], k - 1, (0.5 * k, 10.0, -1.25), channels[k]) for k in range(1, 4)]
    return joints


def frames_for(joints, n=7, seed=0):
    rng = np.random.default_rng(seed)
    width = sum(len(c) for *_, c in joints)
    return np.round(rng.uniform(-180, 180, (n, width)), 6)


@pytest.mark.parametrize("variant", sorted(CHANNEL_VARIANTS))
@pytest.mark.parametrize(
    "style",
    [
        {},
        {"newline": "\r\n"},
        {"indent": "  ", "sep": "\t"},
        {"blank_lines": True, "end_site": "END SITE"},
        {"number": "{:.6e}", "end_site": "end site"},
    ],
    ids=["plain", "crlf", "spaces_tabs", "blank_upper", "scientific"],
)
def test_round_trip_every_channel_variant(tmp_path, variant, style):
    joints = chain(CHANNEL_VARIANTS[variant])
    frames = frames_for(joints)
    ends = {3: (0.0, 5.0, 0.0)}
    path = tmp_path / "in.bvh"
    path.write_bytes(bvh_text(joints, ends, frames, frame_time=0.0083333, **style).encode())
    m = read_bvh(path)
    assert m.skeleton.names == tuple(j[0] for j in joints)
    assert m.skeleton.parents.tolist() == [j[1] for j in joints]
    assert [list(c) for c in m.skeleton.channels] == [j[3] for j in joints]
    np.testing.assert_array_equal(m.skeleton.offsets, [j[2] for j in joints])
    assert m.skeleton.end_sites == ((3, (0.0, 5.0, 0.0)),)
    assert m.frame_time == 0.0083333
    np.testing.assert_allclose(
        m.channels, frames, rtol=1e-6 if "e" in style.get("number", "") else 0
    )
    out = tmp_path / "out.bvh"
    write_bvh(m, out)
    again = read_bvh(out)
    assert again.skeleton == m.skeleton
    assert again.frame_time == m.frame_time
    np.testing.assert_array_equal(again.channels, np.round(m.channels, 6))


def test_exact_round_trip_with_shortest_repr(tmp_path):
    m = smooth_random_motion(genea_skeleton(), 20, seed=3)
    write_bvh(m, tmp_path / "a.bvh", precision=None)
    again = read_bvh(tmp_path / "a.bvh")
    np.testing.assert_array_equal(again.channels, m.channels)
    assert again.skeleton == m.skeleton and again.frame_time == m.frame_time


def test_writer_keeps_text_stable_on_second_pass(tmp_path):
    m = smooth_random_motion(genea_skeleton(), 10, seed=1)
    write_bvh(m, tmp_path / "a.bvh")
    write_bvh(read_bvh(tmp_path / "a.bvh"), tmp_path / "b.bvh")
    assert (tmp_path / "a.bvh").read_text() == (tmp_path / "b.bvh").read_text()


def test_several_roots_and_branching(tmp_path):
    joints = [
        ("A", -1, (0.0, 0.0, 0.0), SIX_ZXY),
        ("A1", 0, (1.0, 0.0, 0.0), ["Zrotation", "Xrotation", "Yrotation"]),
        ("A2", 0, (-1.0, 0.0, 0.0), ["Zrotation", "Xrotation", "Yrotation"]),
        ("B", -1, (5.0, 0.0, 0.0), SIX_ZXY),
    ]
    frames = frames_for(joints, n=3)
    m = parse_bvh(bvh_text(joints, {1: (0, 1, 0), 2: (0, 2, 0)}, frames))
    assert m.skeleton.parents.tolist() == [-1, 0, 0, -1]
    assert parse_bvh(format_bvh(m)).skeleton == m.skeleton


def test_template_without_motion_reads_as_zero_frames(tmp_path):
    text = bvh_text(chain(CHANNEL_VARIANTS["genea_six_everywhere"]), {}, np.zeros((0, 24)))
    template = text[: text.index("MOTION")]
    m = parse_bvh(template)
    assert m.n_frames == 0 and m.channels.shape == (0, 24)
    assert parse_bvh(format_bvh(m)).n_frames == 0


def test_write_is_atomic_and_keeps_old_file_on_failure(tmp_path):
    m = smooth_random_motion(genea_skeleton(), 5)
    path = tmp_path / "x.bvh"
    write_bvh(m, path)
    before = path.read_text()
    bad = m.copy()
    bad.channels[2, 3] = np.nan
    with pytest.raises(ValueError, match="frame 3 has a non-finite value"):
        write_bvh(bad, path)
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["x.bvh"]


GOOD = bvh_text(
    chain(CHANNEL_VARIANTS["root_six_then_zyx"]),
    {3: (0, 1, 0)},
    frames_for(chain(CHANNEL_VARIANTS["root_six_then_zyx"]), n=3),
)
GOOD_LINES = GOOD.splitlines()
FIRST_FRAME = GOOD_LINES.index("MOTION") + 4  # 1-based line number of frame 1


def _replace_line(number: int, new: str) -> str:
    lines = list(GOOD_LINES)
    lines[number - 1] = new
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("\n".join(GOOD_LINES[:15]) + "\n", 15, "unbalanced braces: 4 block"),
        (GOOD[: GOOD.index("MOTION") - 40], 20, "OFFSET needs 3 numbers, got 1"),
        (
            GOOD.rsplit(" ", 5)[0] + "\n",
            FIRST_FRAME + 2,
            "frame 3 has 13 values, expected 18.*truncated",
        ),
        (_replace_line(FIRST_FRAME + 1, "1 2 3"), FIRST_FRAME + 1, "frame 2 has 3 values"),
        (
            _replace_line(FIRST_FRAME, GOOD_LINES[FIRST_FRAME - 1].replace(" ", " abc ", 1)),
            FIRST_FRAME,
            "frame 1 has 19 values",
        ),
        (
            _replace_line(FIRST_FRAME, " ".join(["1.0"] * 17 + ["1,5"])),
            FIRST_FRAME,
            "'1,5' is not a number",
        ),
        (_replace_line(FIRST_FRAME, " ".join(["1.0"] * 17 + ["nan"])), FIRST_FRAME, "non-finite"),
        (GOOD.replace("Frames: 3\n", ""), FIRST_FRAME - 2, "expected 'Frames: <count>'"),
        (
            GOOD.replace("Frame Time:", "Frametime"),
            FIRST_FRAME - 1,
            "expected 'Frame Time: <seconds>'",
        ),
        (
            GOOD.replace("Frames: 3", "Frames: 4"),
            FIRST_FRAME - 2,
            "'Frames: 4' but 3 frame lines follow",
        ),
        (GOOD.replace("Frames: 3", "Frames: three"), FIRST_FRAME - 2, "whole number"),
        (
            GOOD.replace("Frame Time: 0.03333333333333333", "Frame Time: -1"),
            FIRST_FRAME - 1,
            "positive",
        ),
        (
            GOOD.replace("Zrotation Yrotation Xrotation", "Zrotation Wrotation Xrotation", 1),
            9,
            "unknown channel 'Wrotation'",
        ),
        (GOOD.replace("CHANNELS 3", "CHANNELS 4", 1), 9, "says 4 channels but lists 3"),
        (GOOD.replace("}\nMOTION", "}\n}\nMOTION"), 26, "'}' closes nothing"),
        (
            GOOD.replace("OFFSET 0.000000 90.500000 0.000000", "OFFSET 0 x 0"),
            4,
            "OFFSET values must be numbers",
        ),
        (
            GOOD.replace("OFFSET 0.000000 90.500000 0.000000", "OFFSET 0 0"),
            4,
            "OFFSET needs 3 numbers",
        ),
        (GOOD.replace("HIERARCHY", "HIERARCH"), 1, "expected 'HIERARCHY'"),
        (GOOD.replace("JOINT Spine", "JOINT"), 6, "JOINT without a joint name"),
        (GOOD.replace("JOINT Spine", "JOINT Hips"), 6, "already used at line 2"),
        (GOOD.replace("\tOFFSET 0.500000", "\tWIBBLE 0.500000", 1), 8, "unexpected 'WIBBLE'"),
        ("", 1, "empty file"),
        (GOOD.encode("utf-8").replace(b"Spine", b"Sp\xffine"), 6, "not UTF-8"),
    ],
    ids=lambda v: v if isinstance(v, str) and len(v) < 40 else None,
)
def test_bad_input_raises_bvh_error_with_file_and_line(tmp_path, text, line, message):
    path = tmp_path / "bad.bvh"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(BVHError, match=message) as info:
        read_bvh(path)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.path == str(path) and str(path) in str(err)
    if line is not None:
        assert err.line == line, str(err)


def test_missing_file_is_a_bvh_error(tmp_path):
    with pytest.raises(BVHError, match="cannot read file"):
        read_bvh(tmp_path / "missing.bvh")


# ------------------------------------------------------------------------------------------
# property tests
ORDERS = ["".join(p) for p in __import__("itertools").permutations("XYZ")]


@st.composite
def hierarchies(draw):
    n = draw(st.integers(1, 8))
    joints = []
    path: list[int] = []  # ancestors of the previous joint, so parents keep depth-first order
    for j in range(n):
        if j == 0 or (j > 2 and draw(st.booleans()) and draw(st.booleans())):
            parent, path = -1, []
        else:
            parent = draw(st.sampled_from(path))
            path = path[: path.index(parent) + 1]
        path.append(j)
        rot = [f"{a}rotation" for a in draw(st.sampled_from(ORDERS))]
        pos = [f"{a}position" for a in "XYZ"]
        kind = draw(st.sampled_from(["rot", "pos_rot", "rot_pos", "none"]))
        channels = {"rot": rot, "pos_rot": pos + rot, "rot_pos": rot + pos, "none": []}[kind]
        name = draw(st.from_regex(r"[A-Za-z_][A-Za-z0-9_:.\-|]{0,12}", fullmatch=True))
        joints.append(
            (
                f"{name}_{j}",
                parent,
                tuple(draw(st.lists(st.floats(-100, 100), min_size=3, max_size=3))),
                channels,
            )
        )
    ends = {j: (0.0, 1.0, 0.0) for j in range(n) if draw(st.booleans())}
    frames = draw(st.integers(0, 4))
    return joints, ends, frames


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hierarchies(), st.sampled_from(["\n", "\r\n"]), st.integers(0, 2**31))
def test_random_hierarchies_round_trip(spec, newline, seed):
    joints, ends, n_frames = spec
    frames = frames_for(joints, n=n_frames, seed=seed)
    m = parse_bvh(bvh_text(joints, ends, frames, newline=newline, number="{!r}"))
    assert [n for n in m.skeleton.names] == [j[0] for j in joints]
    np.testing.assert_array_equal(m.skeleton.offsets, [j[2] for j in joints])
    np.testing.assert_array_equal(m.channels, frames)
    again = parse_bvh(format_bvh(m, precision=None))
    assert again.skeleton == m.skeleton
    np.testing.assert_array_equal(again.channels, m.channels)


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=400))
def test_random_bytes_raise_only_bvh_error(data):
    with contextlib.suppress(BVHError):
        parse_bvh(data)


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_mutated_files_raise_only_bvh_error(data):
    text = GOOD
    for _ in range(data.draw(st.integers(1, 4))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 8)))
        text = (
            text[:i]
            + data.draw(st.text(alphabet="{} \n\t-.e0123456789ABCMOTIONEndSite:x", max_size=6))
            + text[j:]
        )
    with contextlib.suppress(BVHError):
        parse_bvh(text)


# ------------------------------------------------------------------------------------------
# the fast decimal parser must give exactly what Python's float() gives
NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False, width=64).map(repr),
    st.tuples(st.floats(-1e6, 1e6), st.integers(0, 19)).map(lambda p: f"{p[0]:.{p[1]}f}"),
    st.tuples(st.floats(-1e6, 1e6), st.integers(0, 12)).map(lambda p: f"{p[0]:+.{p[1]}e}"),
    st.from_regex(r"[+-]?0{0,6}[0-9]{1,19}(\.[0-9]{0,22})?", fullmatch=True),
    st.from_regex(r"[+-]?[0-9]{0,3}\.[0-9]{1,25}", fullmatch=True),
    st.sampled_from(
        [
            "-0",
            "-0.000000",
            "+0.0",
            "9007199254740993",
            "9223372036854775807",
            "9223372036854775808.5",
        ]
    ),
)


def _one_joint(n_channels: int) -> str:
    names = ["Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"]
    channels = " ".join(names[:n_channels])
    return f"HIERARCHY\nROOT a\n{{\n\tOFFSET 0 0 0\n\tCHANNELS {n_channels} {channels}\n}}\n"


@settings(max_examples=400, deadline=None)
@given(st.lists(st.lists(NUMBER_TEXT, min_size=6, max_size=6), min_size=1, max_size=30))
def test_frame_values_equal_python_float_bit_for_bit(rows):
    text = _one_joint(6) + f"MOTION\nFrames: {len(rows)}\nFrame Time: 0.1\n"
    text += "\n".join(" ".join(r) for r in rows) + "\n"
    got = parse_bvh(text).channels
    expected = np.array([[float(v) for v in r] for r in rows])
    assert np.array_equal(got, expected)
    assert np.array_equal(np.signbit(got), np.signbit(expected))


def test_long_decimals_round_correctly_on_ties():
    # 2**53 + 1 lies exactly half way between two doubles; 2**63 saturates int64.
    values = [
        "9007199254740993",
        "9007199254740995",
        "0.30000000000000004",
        "9223372036854775808",
        "-9223372036854775809",
    ]
    m = parse_bvh(_one_joint(5) + "MOTION\nFrames: 1\nFrame Time: 0.1\n" + " ".join(values) + "\n")
    assert m.channels[0].tolist() == [float(v) for v in values]


@pytest.mark.slow
@settings(max_examples=5000, deadline=None)
@given(st.lists(st.lists(NUMBER_TEXT, min_size=6, max_size=6), min_size=1, max_size=40))
def test_frame_values_equal_python_float_long_run(rows):
    test_frame_values_equal_python_float_bit_for_bit.hypothesis.inner_test(rows)


@pytest.mark.slow
@settings(max_examples=5000, deadline=None)
@given(st.data())
def test_mutated_files_raise_only_bvh_error_long_run(data):
    test_mutated_files_raise_only_bvh_error.hypothesis.inner_test(data)


@settings(max_examples=500, deadline=None)
@given(
    st.lists(st.text(alphabet="0123456789.+-eE", min_size=1, max_size=8), min_size=3, max_size=3)
)
def test_value_syntax_is_pythons_on_number_characters(tokens):
    # Over these characters float() accepts exactly the BVH number syntax.
    text = _one_joint(3) + "MOTION\nFrames: 1\nFrame Time: 0.1\n" + " ".join(tokens) + "\n"
    try:
        expected = [float(t) for t in tokens]
    except ValueError:
        with pytest.raises(BVHError, match="is not a number"):
            parse_bvh(text)
        return
    if not np.isfinite(expected).all():
        with pytest.raises(BVHError, match="non-finite"):
            parse_bvh(text)
        return
    assert parse_bvh(text).channels[0].tolist() == expected


def test_bvh_stream_writer_on_a_pipe_leaves_the_count_out():
    import io

    from cospeech.motion.bvh_stream import BVHStreamWriter

    class Pipe(io.BytesIO):
        def seekable(self):
            return False

    motion = smooth_random_motion(genea_skeleton(), 7, seed=0)
    out = Pipe()
    writer = BVHStreamWriter(out, motion.skeleton, motion.frame_time)
    writer.write(motion.channels[:1])
    writer.write(motion.channels[1:])
    text = out.getvalue().decode()
    assert "Frames:" not in text and writer.frames == motion.n_frames
    head, rest = text.split("Frame Time:")
    again = parse_bvh(f"{head}Frames: {motion.n_frames}\nFrame Time:{rest}")
    np.testing.assert_allclose(again.channels, motion.channels, atol=1e-6)
