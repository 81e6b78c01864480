"""Headless previews: MP4 with the speech, PNG contact sheet, GIF; frame counts and sizes."""

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

from cospeech.cli import main
from cospeech.errors import ConfigError
from cospeech.motion import genea_skeleton, read_bvh, smooth_random_motion
from cospeech.motion.resample import resample
from cospeech.render import VIEWS, render_motion


@pytest.fixture(scope="module")
def clip(corpus):
    bvh = sorted((corpus / "val" / "bvh").glob("*.bvh"))[0]
    return bvh, corpus / "val" / "wav" / f"{bvh.stem}.wav"


def test_mp4_of_a_synthetic_clip_has_every_frame_its_size_and_the_speech(clip, tmp_path, capsys):
    bvh, wav = clip
    out = tmp_path / "preview.mp4"
    args = ["render", str(bvh), str(bvh), "--titles", "generated", "natural", "--audio", str(wav)]
    assert main([*args, "--duration", "4", "-o", str(out)]) == 0
    assert "120 frames, 720x720" in capsys.readouterr().out
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == 120 and seconds == pytest.approx(4.0, abs=0.05)
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert meta["size"] == (720, 720) and meta["fps"] == pytest.approx(30)
    first = np.frombuffer(next(reader), np.uint8).reshape(720, 720, 3)
    assert (first < 128).any() and (first > 200).mean() > 0.5  # dark bones on a white figure
    reader.close()
    assert _has_audio(out)


def _has_audio(path) -> bool:
    import subprocess

    probe = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)],
        capture_output=True,
        text=True,
    )
    return "Audio: aac" in probe.stderr


def test_png_contact_sheet_tiles_the_chosen_poses(clip, tmp_path):
    bvh, _ = clip
    result = render_motion(tmp_path / "sheet.png", [bvh], sheet_frames=6, panel=200)
    image = Image.open(result.path)
    # 6 poses, 4 per row: 2 rows of (2 views x 200) by 4 columns of 200.
    assert result.frames == 6 and image.size == (800, 800) and image.mode == "RGB"
    pixels = np.asarray(image)
    assert (pixels < 128).any()
    # The last row's two missing cells stay white.
    assert (pixels[400:, 400:] == 255).all()


def test_gif_drops_frames_evenly_to_its_rate(tmp_path):
    motion = smooth_random_motion(genea_skeleton(), 60)
    result = render_motion(tmp_path / "a.gif", [motion], views=["front"], panel=120, gif_fps=10)
    image = Image.open(result.path)
    assert result.frames == 20 and image.n_frames == 20 and image.size == (120, 120)
    assert image.info["duration"] == 100


def test_views_project_a_y_up_character_facing_z():
    point = np.array([1.0, 2.0, 3.0])
    assert VIEWS["front"].project(point).tolist() == [1.0, 2.0]
    assert VIEWS["side"].project(point).tolist() == [-3.0, 2.0]


def test_bad_render_requests_say_what_was_expected(clip, tmp_path):
    bvh, _ = clip
    with pytest.raises(ConfigError, match=r"unknown output format; expected one of \.png"):
        render_motion(tmp_path / "a.avi", [bvh])
    with pytest.raises(ConfigError, match="unknown view"):
        render_motion(tmp_path / "a.png", [bvh], views=["back"])
    with pytest.raises(ConfigError, match="no frames between 100 s"):
        render_motion(tmp_path / "a.png", [bvh], start=100)
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_a_failing_render_leaves_an_existing_file_alone(clip, tmp_path, monkeypatch):
    bvh, _ = clip
    out = tmp_path / "preview.mp4"
    out.write_bytes(b"the earlier render")
    motion = read_bvh(bvh)
    monkeypatch.setattr(imageio_ffmpeg, "get_ffmpeg_exe", lambda: "/bin/false")
    with pytest.raises(ConfigError, match="ffmpeg failed"):
        render_motion(out, [motion], duration=1)
    assert out.read_bytes() == b"the earlier render"
    assert [p.name for p in tmp_path.iterdir()] == ["preview.mp4"]


def test_motions_at_two_rates_share_the_first_ones_clock(tmp_path):
    motion = smooth_random_motion(genea_skeleton(), 60, 30.0, seed=2)
    fast = resample(motion, 60)
    with pytest.warns(UserWarning, match=r"1 motion\(s\) at another rate \(fast at 60 fps\)"):
        render_motion(tmp_path / "mixed.png", [motion, fast], titles=["slow", "fast"], panel=100)
    render_motion(tmp_path / "same.png", [motion, motion], titles=["slow", "fast"], panel=100)
    # 60 fps to 30 is every other frame: the same picture as the motion twice.
    mixed, same = (np.asarray(Image.open(tmp_path / f"{n}.png")) for n in ("mixed", "same"))
    assert (mixed == same).all()
