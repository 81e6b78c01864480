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
"""

from __future__ import annotations

import json
import sys
import types
from pathlib import Path

import numpy as np
import torch

HERE = Path(__file__).parent


def main(seed_dir: Path) -> None:
    torch.cuda.LongTensor = lambda *size: torch.empty(*size, dtype=torch.long)  # type: ignore[assignment,misc]
    torch.cuda.BoolTensor = lambda *size: torch.empty(*size, dtype=torch.bool)  # type: ignore[assignment,misc]
    sys.path.insert(0, str(seed_dir))
    import common.model as seed

    functional = types.SimpleNamespace(**vars(torch.nn.functional))
    functional.dropout = lambda x, *args, **kwargs: x
    seed.F = functional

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


if __name__ == "__main__":
    main(Path(sys.argv[1]).resolve())
