"""The contract kit on this package's parts: what cospeech checks its own parts with."""

import pytest
from my_parts import CausalContentAttention, GRUGesture, JerkLoss

from cospeech.testing import check_part


@pytest.mark.parametrize("part", [CausalContentAttention, GRUGesture, JerkLoss])
def test_the_part_keeps_its_kinds_contract(part):
    check_part(part)
