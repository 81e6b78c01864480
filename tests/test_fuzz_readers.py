"""Fuzzing every reader: whatever the bytes, only cospeech's own errors come out.

Each reader gets mutated versions of a valid file (chunks replaced by characters that matter to
its syntax, bytes flipped, files cut short) and arbitrary input. A few hundred cases per reader
run in CI; the ``slow`` long runs take thousands (``pytest -m slow tests/test_fuzz_readers.py``).
The BVH reader's own fuzzing lives in ``tests/motion/test_bvh.py``.
"""

from __future__ import annotations

import contextlib
import copy
import io
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import soundfile
import torch
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cospeech.config import instantiate, load_config, recipe_section, resolve_recipe
from cospeech.data.genea2022 import read_metadata
from cospeech.data.transcript import read_transcript
from cospeech.errors import CospeechError
from cospeech.features.pipeline import FeaturePipeline
from cospeech.generate import GenerationInput, Generator
from cospeech.motion import Motion
from cospeech.motion.representations import REPRESENTATIONS

CI_CASES, LONG_CASES = 200, 4000


def fuzz(target: Callable[[Any], None], ci: int = CI_CASES, long: int = LONG_CASES):
    """A CI test of ``ci`` cases and a ``slow`` test of ``long`` cases of one fuzz target."""
    common = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}
    fast = settings(max_examples=ci, **common)(given(data=st.data())(target))
    slow = pytest.mark.slow(settings(max_examples=long, **common)(given(data=st.data())(target)))
    return fast, slow


def mutate(data: st.DataObject, text: bytes, alphabet: bytes) -> bytes:
    """Up to 5 edits: a span replaced by syntax characters, a byte flipped, or a cut."""
    for _ in range(data.draw(st.integers(1, 5))):
        kind = data.draw(st.sampled_from(["splice", "flip", "cut"]))
        i = data.draw(st.integers(0, len(text)))
        if kind == "splice":
            j = data.draw(st.integers(i, min(len(text), i + 12)))
            chunk = data.draw(st.lists(st.sampled_from(list(alphabet)), max_size=8))
            text = text[:i] + bytes(chunk) + text[j:]
        elif kind == "flip" and i < len(text):
            text = text[:i] + bytes([text[i] ^ data.draw(st.integers(1, 255))]) + text[i + 1 :]
        elif kind == "cut":
            text = text[:i]
    return text


def scratch(content: bytes, suffix: str) -> Path:
    path = Path(tempfile.mkdtemp()) / f"input{suffix}"
    path.write_bytes(content)
    return path


def only_library_errors(read: Callable[[Path], object], content: bytes, suffix: str) -> None:
    path = scratch(content, suffix)
    with contextlib.suppress(CospeechError):
        read(path)


# ------------------------------------------------------------------------------------------
TRANSCRIPT = b"0.0\t0.45\tyeah,\n0.45\t0.9\tso\n1.2\t1.5\t#laugh#\n1.5\t1.5\t\n1.6\t2.2\tthere is\n"


def _transcript(data: st.DataObject) -> None:
    text = data.draw(
        st.one_of(
            st.binary(max_size=200),
            st.just(TRANSCRIPT).map(lambda t: mutate(data, t, b"\t\n\r .-+e0123456789nainf#,\xff")),
        )
    )
    only_library_errors(read_transcript, text, ".tsv")


test_transcript_reader_raises_only_transcript_errors, test_transcript_fuzz_long_run = fuzz(
    _transcript
)

# ------------------------------------------------------------------------------------------
METADATA = b"fname,has_finger,speaker_id\ntrn_0001,finger_incl,1\ntrn_0002,no_finger,17\n"


def _metadata(data: st.DataObject) -> None:
    text = data.draw(
        st.one_of(
            st.binary(max_size=200),
            st.just(METADATA).map(
                lambda t: mutate(data, t, b',\n\r "-0123456789finger_inclno\xef\xbb\xbf')
            ),
        )
    )
    n_speakers = data.draw(st.sampled_from([None, 17]))
    only_library_errors(lambda p: read_metadata(p, n_speakers), text, ".csv")


test_metadata_reader_raises_only_metadata_errors, test_metadata_fuzz_long_run = fuzz(_metadata)

# ------------------------------------------------------------------------------------------
RECIPE = yaml.safe_load(resolve_recipe("genea2022_fsh").read_text())


def _leaf_paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    if isinstance(node, dict):
        out = [prefix] if prefix else []
        for k, v in node.items():
            out += _leaf_paths(v, (*prefix, k))
        return out
    if isinstance(node, list):
        out = [prefix]
        for i, v in enumerate(node):
            out += _leaf_paths(v, (*prefix, i))
        return out
    return [prefix]


RECIPE_PATHS = [
    p for p in _leaf_paths(RECIPE["data"]) if p[:1] in (("features",), ("representation",))
]
ODD_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**40), 2**40),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["os.system", "builtins.eval", "subprocess.Popen", "log_mel", "expmap"]),
    st.lists(st.integers(-3, 100), max_size=4),
    st.dictionaries(st.sampled_from(["class_path", "init_args", "x"]), st.integers(), max_size=2),
)


def edit_tree(
    data: st.DataObject, tree: Any, paths: list[tuple], values: st.SearchStrategy
) -> None:
    """1-3 edits of a nested dict/list: the node at a drawn path removed or replaced."""
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(paths))
        parent, node = None, tree
        for key in path:
            parent = node
            in_dict = isinstance(node, dict) and key in node
            if in_dict or (isinstance(node, list) and isinstance(key, int) and key < len(node)):
                node = node[key]
            else:
                parent = None  # an earlier edit removed the way there
                break
        if parent is None:
            continue
        if isinstance(parent, dict) and data.draw(st.booleans()):
            del parent[path[-1]]
        else:
            parent[path[-1]] = data.draw(values)


def _build_recipe_parts(path: Path) -> None:
    # What `cospeech preprocess --recipe FILE` builds before it reads any data.
    config = load_config(path)
    FeaturePipeline.from_config(recipe_section(config, "features"))
    instantiate(recipe_section(config, "representation"), REPRESENTATIONS, field="representation")


def _recipe(data: st.DataObject) -> None:
    recipe = {"data": yaml.safe_load(yaml.safe_dump(RECIPE["data"]))}
    edit_tree(data, recipe["data"], RECIPE_PATHS, ODD_VALUES)
    text = yaml.safe_dump(recipe, allow_unicode=True).encode()
    if data.draw(st.integers(0, 3)) == 0:  # sometimes break the YAML itself
        text = mutate(data, text, b":-[]{}\n \t'\"&*!|>#%@`")
    only_library_errors(_build_recipe_parts, text, ".yaml")


test_recipe_reader_raises_only_config_errors, test_recipe_fuzz_long_run = fuzz(_recipe)


# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def checkpoint_case(tiny_checkpoint, corpus, tmp_path_factory):
    """The tiny checkpoint's bytes and contents, and one second of speech to generate for."""
    root = tmp_path_factory.mktemp("fuzz_ckpt")
    wav = sorted((corpus / "val" / "wav").glob("*.wav"))[0]
    audio, rate = soundfile.read(wav)
    soundfile.write(root / "speech.wav", audio[:rate], rate)
    content = tiny_checkpoint.read_bytes()
    loaded = torch.load(tiny_checkpoint, map_location="cpu", weights_only=True)
    paths = [("state_dict", k) for k in loaded["state_dict"]]
    for key in ("cospeech", "hyper_parameters"):
        paths += [(key, *p) for p in _leaf_paths(loaded[key])]
    return content, loaded, paths, root / "speech.wav"


ODD_TENSORS = st.sampled_from(
    [torch.zeros(0), torch.zeros(3), torch.full((2, 2), float("nan")), torch.ones(1, 1, 1)]
)


def _checkpoint(data: st.DataObject, checkpoint_case) -> None:
    content, loaded, paths, speech = checkpoint_case
    if data.draw(st.integers(0, 3)) == 0:  # the file's bytes
        blob = mutate(data, content, bytes(range(256)))
    else:  # its contents: fields removed or replaced by values of other kinds
        checkpoint = copy.deepcopy(loaded)
        edit_tree(data, checkpoint, paths, st.one_of(ODD_VALUES, ODD_TENSORS))
        buffer = io.BytesIO()
        torch.save(checkpoint, buffer)
        blob = buffer.getvalue()
    path = scratch(blob, ".ckpt")
    with contextlib.suppress(CospeechError):
        generator = Generator.from_checkpoint(path, prenet_dropout=False)
        # What loads must also generate, or fail with a library error.
        motion = generator.generate_many([GenerationInput(speech, None, 0)])[0]
        assert isinstance(motion, Motion) and motion.n_frames > 0


(
    test_checkpoint_reader_raises_only_checkpoint_errors,
    test_checkpoint_fuzz_long_run,
) = fuzz(_checkpoint, ci=100, long=2000)
