"""The contract kit: the checks every part of its kind must pass, for your parts and ours.

A plugin author runs them in their own tests::

    from cospeech.testing import check_part
    from my_parts import GRUGesture, JerkLoss

    def test_my_parts():
        check_part(GRUGesture)   # or check_network(GRUGesture)
        check_part(JerkLoss)

Each check builds a small example of the part from its class's
:meth:`~cospeech.parts.Part.example_args` (plus the sizes its kind gives), runs it on
synthetic inputs and raises :class:`ContractError` naming the rule broken: shapes, padded
frames, ``state_dict`` and spec round trips, seeded generation, streaming. cospeech's own
contract tests run the same checks over every registered part, an installed plugin's too.
"""

from __future__ import annotations

from typing import Any

from cospeech.testing.attention import check_attention
from cospeech.testing.examples import ContractError, example
from cospeech.testing.features import check_extractor
from cospeech.testing.losses import check_loss_term
from cospeech.testing.networks import check_network
from cospeech.testing.representations import check_representation
from cospeech.testing.transcribers import check_transcriber

__all__ = [
    "ContractError",
    "check_attention",
    "check_extractor",
    "check_loss_term",
    "check_network",
    "check_part",
    "check_representation",
    "check_transcriber",
    "example",
]


def check_part(part: Any) -> None:
    """Runs the check of the part's kind (found from its base class).

    Raises:
        ContractError: The part breaks its kind's contract.
        TypeError: It is of no kind the kit checks.
    """
    from cospeech.features import FeatureExtractor
    from cospeech.losses import LossTerm
    from cospeech.models import GestureNetwork
    from cospeech.models.tacotron2.attention import Attention
    from cospeech.motion import MotionRepresentation
    from cospeech.transcribe import Transcriber

    cls = part if isinstance(part, type) else type(part)
    checks: list[tuple[type, Any]] = [
        (GestureNetwork, check_network),
        (Attention, check_attention),
        (LossTerm, check_loss_term),
        (FeatureExtractor, check_extractor),
        (MotionRepresentation, check_representation),
        (Transcriber, check_transcriber),
    ]
    for base, check in checks:
        if issubclass(cls, base):
            check(part)
            return
    raise TypeError(
        f"{cls.__name__}: not a part the kit checks (a network, attention, loss term, feature "
        "extractor, motion representation or transcriber)"
    )
