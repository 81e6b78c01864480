import numpy as np
import pytest
import torch

from cospeech.data import Clip
from cospeech.features import LogMelExtractor, MFCCExtractor
from cospeech.features.torch_spectral import TorchLogMelExtractor, TorchMFCCExtractor

DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize(
    ("reference", "torch_version", "tolerance"),
    [(LogMelExtractor, TorchLogMelExtractor, 1e-5), (MFCCExtractor, TorchMFCCExtractor, 1e-4)],
    ids=["log_mel", "mfcc"],
)
def test_equals_librosa(arctic_clip, device, reference, torch_version, tolerance):
    expected = reference()(arctic_clip)
    got = torch_version(device=device)(arctic_clip)
    assert got.shape == expected.shape and got.dtype == np.float32
    np.testing.assert_allclose(got, expected, rtol=0, atol=tolerance)


@pytest.mark.parametrize("extractor", [TorchLogMelExtractor, TorchMFCCExtractor])
def test_batch_of_unequal_clips_equals_one_by_one(arctic_clip, extractor):
    e = extractor(device="cpu")
    short = Clip(arctic_clip.audio[: 44100 * 2 + 123], 44100, name="short")
    batch = e.extract_batch([arctic_clip, short])
    for clip, values in zip([arctic_clip, short], batch, strict=True):
        np.testing.assert_allclose(values, e.extract(clip), atol=1e-4)
        assert len(values) == 1 + len(clip.audio) // 1470
