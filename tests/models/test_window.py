"""The locality attention's window tables equal the seed's window rule, block by block."""

import pytest
import torch

from cospeech.models.tacotron2.attention.window import (
    StepSlice,
    StepWindow,
    WindowedMemory,
    step_windows,
)


def test_windows_follow_the_seeds_rule():
    lengths, window, halo, max_len = torch.tensor([40, 9, 1]), 3, 2, 40
    at = step_windows(torch.arange(45), lengths, window, halo, max_len, torch.float64)
    for t in range(45):
        for b, n in enumerate(lengths.tolist()):
            first, last = min(max(t - window, 0), n - 1), min(t + window, n - 1)
            allowed = at.blocked[t, b] == 0
            assert at.frames[t, b][allowed].tolist() == list(range(first, last + 1))
            assert (at.frames[t, b] < max_len).all()
            assert at.rows[t, b * 7 : (b + 1) * 7].tolist() == (at.frames[t, b] + b * 40).tolist()
            around = list(range(first - halo, first + 7 + halo))
            assert at.halo[t, b].tolist() == [min(max(f, 0), max_len - 1) for f in around]
            assert at.inside[t, b, 0].tolist() == [float(0 <= f < max_len) for f in around]


@pytest.mark.parametrize("block", [1, 7, 256])
def test_every_block_size_gives_each_steps_own_window(block):
    lengths, max_len = torch.tensor([30, 12]), 30
    memory = WindowedMemory(None, None, torch.zeros(()), window=4, halo=3, block=block)  # type: ignore[arg-type]
    for step in [0, 1, 6, 7, 8, 15, 16, 17, 29, 35, 2]:  # in order, past the end, then back
        got = memory.at(step, lengths, max_len, torch.float32)
        alone = step_windows(torch.tensor([step]), lengths, 4, 3, max_len, torch.float32)
        # A slice exactly while every window starts at max(step - 4, 0): up to 4 steps past
        # the shorter item's last frame (11).
        assert isinstance(got, StepSlice) == (step <= 15)
        if isinstance(got, StepSlice):
            start = max(step - 4, 0)
            assert (got.start, got.width) == (start, min(9, max_len - start))
            frames = start + torch.arange(got.width).expand(2, -1)
            torch.testing.assert_close(alone.frames[0][:, : got.width], frames)
            torch.testing.assert_close(got.blocked, alone.blocked[0][:, : got.width])
            assert (alone.blocked[0][:, got.width :] == -torch.inf).all()  # only clamped ones cut
        else:
            for a, b in zip(got, alone, strict=True):
                torch.testing.assert_close(a, b[0])
    other = torch.tensor([5, 30])  # another sequence's lengths: tables rebuilt
    alone = step_windows(torch.tensor([12]), other, 4, 3, max_len, torch.float32)
    got = memory.at(12, other, max_len, torch.float32)
    assert isinstance(got, StepWindow)
    torch.testing.assert_close(got.frames, alone.frames[0])
