"""Records the seed code's teacher-forced outputs on the parity fixture's padded batch.

Not a test: it writes ``seed_padded_postnet.npz`` (``tf_decoder_out``, ``tf_postnet_out``, both
(2, 78, 90), zero past each length as the seed's ``parse_output`` leaves them) by running the
seed's own ``Tacotron2`` (cjerry1243/Tacotron2-SpeechGesture, ``Tacotron2/common/model.py``,
unmodified) with the weights and inputs of ``tacotron2_small_parity.npz``, every dropout off and
BatchNorm in eval mode, as that fixture was recorded. It replaces that fixture's ``tf_postnet_out``,
which has the wrong shape (see README.md). Two shims, neither touching the arithmetic: the seed
builds its masks with ``torch.cuda.*Tensor`` (made CPU tensors here), and its prenet drops out even
in eval mode (its ``F.dropout`` is made the identity, as for the fixture)::

    python tests/data/make_seed_padded_postnet.py SEED_CHECKOUT/Tacotron2
    python tests/data/make_seed_padded_postnet.py SEED_CHECKOUT/Tacotron2 --paper-size

The second prints cospeech's difference to the seed's code at paper size instead.
"""

from __future__ import annotations

import json
import sys
import types
from pathlib import Path

import numpy as np
import torch

HERE = Path(__file__).parent


def _shims(seed_dir: Path) -> None:
    """CPU masks and no dropout for the seed's code (its arithmetic untouched)."""
    torch.cuda.LongTensor = lambda *size: torch.empty(*size, dtype=torch.long)  # type: ignore[assignment,misc]
    torch.cuda.BoolTensor = lambda *size: torch.empty(*size, dtype=torch.bool)  # type: ignore[assignment,misc]
    sys.path.insert(0, str(seed_dir))
    import common.model as seed

    functional = types.SimpleNamespace(**vars(torch.nn.functional))
    functional.dropout = lambda x, *args, **kwargs: x
    seed.F = functional


def main(seed_dir: Path) -> None:
    _shims(seed_dir)
    import common.model as seed

    fixture = np.load(HERE / "tacotron2_small_parity.npz")
    hparams = types.SimpleNamespace(**json.loads(str(fixture["hparams"])))
    model = seed.Tacotron2(hparams)
    state = {
        k.removeprefix("state_dict/"): torch.from_numpy(np.array(fixture[k]))
        for k in fixture.files
        if k.startswith("state_dict/")
    }
    model.load_state_dict(state)
    model.eval()
    inputs = torch.from_numpy(fixture["inputs"])
    lengths = torch.from_numpy(fixture["lengths"]).long()
    targets = torch.from_numpy(fixture["targets"])
    with torch.no_grad():
        decoder, postnet, _, _ = model((inputs, lengths, targets, int(lengths.max()), lengths))
    np.testing.assert_allclose(decoder.numpy(), fixture["tf_decoder_out"], atol=1e-6)
    np.savez(
        HERE / "seed_padded_postnet.npz",
        tf_decoder_out=decoder.numpy(),
        tf_postnet_out=postnet.numpy(),
    )
    print(f"wrote {HERE / 'seed_padded_postnet.npz'}: postnet {tuple(postnet.shape)}")


def paper_size(seed_dir: Path) -> None:
    """Prints |cospeech - seed's code| on a padded batch at paper size (seeded random weights)."""
    _shims(seed_dir)
    import common.model as seed
    from common.hparams import create_hparams

    from cospeech.models import Tacotron2Gesture
    from cospeech.models.tacotron2.reference import (
        SeedPaddingTacotron2Gesture,
        from_reference_checkpoint,
    )

    torch.manual_seed(0)
    reference = seed.Tacotron2(types.SimpleNamespace(**vars(create_hparams())))
    for m in reference.modules():  # BatchNorm statistics that are not the identity
        if isinstance(m, torch.nn.BatchNorm1d):
            m.running_mean.uniform_(-0.5, 0.5)
            m.running_var.uniform_(0.5, 2.0)
    reference.eval()
    x, y, lengths = torch.randn(2, 427, 90), 0.5 * torch.randn(2, 78, 90), torch.tensor([90, 70])
    x[1, :, 70:], y[1, :, 70:] = 0, 0
    with torch.no_grad():
        dec, post, _, _ = reference((x, lengths, y, 90, lengths))

    class Masked(SeedPaddingTacotron2Gesture):  # the postnet input before the fix
        refine = Tacotron2Gesture.refine

    for label, cls in (
        ("masked postnet input", Masked),
        ("the seed's", SeedPaddingTacotron2Gesture),
    ):
        net = from_reference_checkpoint(
            {"state_dict": reference.state_dict()},
            model_class=cls,
            inference_prenet_dropout=False,
            p_attention_dropout=0.0,
            p_decoder_dropout=0.0,
        ).eval()
        with torch.no_grad():
            out = net(x.transpose(1, 2), lengths, y.transpose(1, 2))
        for i, n in enumerate(lengths.tolist()):
            d = (out.postnet.transpose(1, 2)[i, :, :n] - post[i, :, :n]).abs()
            e = (out.decoder.transpose(1, 2)[i, :, :n] - dec[i, :, :n]).abs().max()
            print(
                f"{label}: item {i} (length {n}): postnet max diff {d.max():.3g} at frame "
                f"{int(d.max(0).values.argmax())}, decoder {e:.2g}"
            )


if __name__ == "__main__":
    if "--paper-size" in sys.argv:
        paper_size(Path(sys.argv[1]).resolve())
    else:
        main(Path(sys.argv[1]).resolve())
