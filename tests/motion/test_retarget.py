"""Retargeting between skeletons of every kind the project makes (cospeech.motion.retarget)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cospeech.cli import main
from cospeech.errors import BVHError, JointMapError, RetargetError
from cospeech.motion import format_bvh, parse_bvh, read_bvh, smooth_random_motion
from cospeech.motion.kinematics import joint_positions
from cospeech.motion.retarget import (
    Character,
    Retargeter,
    find_roles,
    match_joints,
    read_joint_map,
)
from cospeech.motion.retarget.examples import EXAMPLE_CHARACTERS, example_character
from cospeech.motion.skeleton import Motion, Skeleton

NAMES = list(EXAMPLE_CHARACTERS)
SKELETONS = {name: example_character(name) for name in NAMES}


def clip(name: str, frames: int = 60, seed: int = 0) -> Motion:
    return smooth_random_motion(SKELETONS[name], frames, seed=seed)


def character(name: str, fps: float = 30.0) -> Character:
    return Character(SKELETONS[name], fps, name)


def test_the_test_skeletons_differ_in_every_way_the_issue_names():
    sk = SKELETONS
    assert len({s.n_joints for s in sk.values()}) == len(sk)  # joint counts
    orders = {s.rotation_order(1) for s in sk.values()}
    assert {"ZXY", "ZYX", "XYZ", "YXZ"} <= orders  # channel orders
    fingers = {n: sum("index" in r for r in find_roles(s).roles) for n, s in sk.items()}
    assert fingers == {"genea": 8, "smplx": 6, "mixamo": 6, "biped": 6, "plain": 0, "unreal": 6}
    thumbs_only = {n for n, s in sk.items() if "ring" not in " ".join(find_roles(s).roles)}
    assert thumbs_only == {"biped", "plain"}  # Biped's two fingers; none at all
    assert "b_l_arm_twist" in sk["genea"].names and "upperarm_twist_01_l" in sk["unreal"].names
    assert "LeftForeArmRoll" in sk["plain"].names and "LHipJoint" in sk["plain"].names


@pytest.mark.parametrize(("name", "scheme"), [(n, "auto" if n == "unreal" else n) for n in NAMES])
def test_each_naming_scheme_is_recognised(name, scheme):
    assert find_roles(SKELETONS[name]).scheme == scheme


def test_roles_follow_each_schemes_meaning_of_shoulder():
    def role(name, r):
        found = find_roles(SKELETONS[name]).roles
        return SKELETONS[name].names[found[r]]

    assert role("smplx", "left_arm") == "left_shoulder"  # SMPL-X's shoulder is the upper arm
    assert role("smplx", "left_shoulder") == "left_collar"
    assert role("mixamo", "left_shoulder") == "mixamorig:LeftShoulder"  # Mixamo's: the clavicle
    assert role("biped", "left_thumb1") == "Bip01 L Finger0"
    assert role("biped", "left_index3") == "Bip01 L Finger12"
    assert role("unreal", "left_forearm") == "lowerarm_l"
    assert role("unreal", "hips") == "pelvis"


def test_biovision_style_names_put_the_shoulder_below_the_collar():
    # Biovision's LeftCollar / LeftShoulder / LeftElbow / LeftWrist: the shoulder is the arm.
    names = ["Hips", "Chest", "LeftCollar", "LeftShoulder", "LeftElbow", "LeftWrist"]
    skeleton = Skeleton(
        tuple(names), np.array([-1, 0, 1, 2, 3, 4]),
        np.array([[0, 90, 0], [0, 20, 0], [3, 15, 0], [10, 0, 0], [28, 0, 0], [25, 0, 0.0]]),
        (("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"),)
        + (("Zrotation", "Xrotation", "Yrotation"),) * 5,
    )  # fmt: skip
    roles = {r: names[j] for r, j in find_roles(skeleton).roles.items()}
    assert roles["left_shoulder"] == "LeftCollar" and roles["left_arm"] == "LeftShoulder"
    assert roles["left_forearm"] == "LeftElbow" and roles["left_hand"] == "LeftWrist"


def test_spines_of_different_lengths_pair_by_place_in_order():
    found = match_joints(SKELETONS["genea"], SKELETONS["mixamo"])  # 4 spine joints onto 3
    spine = {t: s for t, s in found.pairs.items() if t.startswith("mixamorig:Spine")}
    assert spine == {
        "mixamorig:Spine": "b_spine0",
        "mixamorig:Spine1": "b_spine2",
        "mixamorig:Spine2": "b_spine3",  # the chest, where the arms branch
    }
    assert "b_spine1" in found.dropped
    back = match_joints(SKELETONS["mixamo"], SKELETONS["genea"])  # 3 onto 4: one held
    assert "b_spine1" in back.held and back.pairs["b_spine3"] == "mixamorig:Spine2"


@pytest.mark.parametrize(("source", "target"), list(itertools.permutations(NAMES, 2)))
def test_every_pair_keeps_the_bone_directions_through_a_bvh_file(source, target):
    motion = clip(source)
    retarget = Retargeter(motion.skeleton, character(target))
    result = parse_bvh(format_bvh(retarget(motion)))  # as a reader of the file sees it
    assert result.skeleton.n_joints == SKELETONS[target].n_joints
    assert result.n_frames == motion.n_frames
    agreement = retarget.agreement(motion, result)
    assert len(agreement.bones) >= 15
    assert agreement.mean >= 0.99 and agreement.worst[1] >= 0.999
    # Branches (thighs off the hips, collarbones off the chest) as the rest shapes allow.
    assert agreement.branches_mean > 0.85


def test_a_skeleton_onto_itself_is_the_same_motion():
    motion = clip("genea", 90)
    result = Retargeter(motion.skeleton, character("genea"))(motion)
    np.testing.assert_allclose(joint_positions(result), joint_positions(motion), atol=1e-9)


def test_the_source_rest_pose_puts_an_a_pose_character_in_the_sources_t_pose():
    rest = SKELETONS["genea"]
    motion = Motion(rest, rest.rest_channels()[None].repeat(3, 0))
    result = Retargeter(rest, character("mixamo"))(motion)
    pos = joint_positions(result)[0]
    names = SKELETONS["mixamo"].names
    arm = pos[names.index("mixamorig:LeftForeArm")] - pos[names.index("mixamorig:LeftArm")]
    assert arm[0] > 0 and abs(arm[1]) < 1e-9 * np.linalg.norm(arm)  # horizontal, as GENEA's
    # At rest the character's own A-pose arm points 45 degrees down.
    own = Retargeter(SKELETONS["mixamo"], character("mixamo"))
    pos = joint_positions(own(Motion(own.source, own.source.rest_channels()[None])))[0]
    arm = pos[names.index("mixamorig:LeftForeArm")] - pos[names.index("mixamorig:LeftArm")]
    assert arm[1] == pytest.approx(-arm[0])


def test_a_z_up_character_gets_its_up_and_its_facing():
    source = SKELETONS["genea"]
    motion = clip("genea")
    retarget = Retargeter(source, character("biped"))  # Z up, facing -Y, inches
    np.testing.assert_array_equal(retarget.axes, [[1, 0, 0], [0, 0, 1], [0, -1, 0]])
    result = retarget(motion)
    names = SKELETONS["biped"].names
    head = joint_positions(result)[:, names.index("Bip01 Head")]
    pelvis = joint_positions(result)[:, names.index("Bip01 Pelvis")]
    assert np.all(head[:, 2] - pelvis[:, 2] > 0.8 * np.linalg.norm(head - pelvis, axis=1))
    # The root moves as the source's, scaled to inches and turned into Z up.
    s_pos = joint_positions(motion)[:, source.index("b_root")]
    moved = (s_pos - s_pos[0]) * retarget.scale
    np.testing.assert_allclose(pelvis[:, 2] - pelvis[0, 2], moved[:, 1], atol=1e-6)
    np.testing.assert_allclose(pelvis[:, 1] - pelvis[0, 1], -moved[:, 2], atol=1e-6)
    assert retarget.scale == pytest.approx(1 / 2.54, rel=0.05)


def test_root_translation_is_scaled_by_the_hip_heights():
    source = SKELETONS["genea"]
    channels = np.tile(source.rest_channels(), (5, 1))
    channels[:, 0] = np.arange(5) * 10.0  # body_world walks along X
    motion = Motion(source, channels)
    retarget = Retargeter(source, character("plain"))  # metres
    hips = joint_positions(retarget(motion))[:, SKELETONS["plain"].index("Hips")]
    np.testing.assert_allclose(np.diff(hips[:, 0]), 10.0 * retarget.scale)
    assert retarget.scale == pytest.approx(0.01, rel=0.05)


def test_the_frame_rate_is_converted_to_the_characters():
    motion = clip("genea", 90)  # 3 s at 30 fps
    result = Retargeter(motion.skeleton, character("mixamo", fps=24.0))(motion)
    assert result.fps == pytest.approx(24.0) and result.n_frames == 72
    kept = Retargeter(motion.skeleton, character("mixamo", fps=24.0), fps=0)(motion)
    assert kept.n_frames == 90


def test_a_stream_of_pieces_equals_one_call():
    motion = clip("smplx", 50)
    retarget = Retargeter(motion.skeleton, character("unreal"), fps=0)
    whole = retarget(motion).channels
    stream = retarget.stream()
    pieces = [stream.push(motion.slice_frames(slice(a, a + 3))) for a in range(0, 50, 3)]
    np.testing.assert_allclose(np.concatenate([p.channels for p in pieces]), whole, atol=1e-9)


def test_rest_frame_of_a_character_whose_zero_pose_is_a_line(tmp_path):
    # LAFAN1-like: every offset along +X; frame 0 stands the body up.
    target = SKELETONS["mixamo"]
    along_x = np.linalg.norm(target.offsets, axis=1)[:, None] * np.array([[1.0, 0, 0]])
    line = Skeleton(target.names, target.parents, along_x, target.channels, target.end_sites)
    with pytest.warns(
        UserWarning, match="zero pose lays every bone along one axis.*--rest-frame 0"
    ):
        stand = Retargeter(target, Character(line, 30.0, "line"), fps=0)
    up = stand(Motion(target, target.rest_channels()[None]))
    path = tmp_path / "line.bvh"
    up.to_bvh(path)
    motion = clip("genea")
    retarget = Retargeter(motion.skeleton, Character.read(path, rest_frame=0), fps=0)
    assert retarget.axes.tolist() == np.eye(3).tolist()  # found from the standing frame
    assert retarget.agreement(motion, retarget(motion)).mean >= 0.99
    with pytest.raises(Exception, match=r"rest frame 5: the file has 1 frame \(0\)"):
        Character.read(path, rest_frame=5)


def test_a_map_file_overrides_pairs_and_holds_joints(tmp_path):
    source, target = SKELETONS["genea"], SKELETONS["mixamo"]
    path = tmp_path / "map.yaml"
    path.write_text(
        "joints:\n  mixamorig:Spine1: b_spine1\n  mixamorig:LeftHandThumb1: null\n",
        encoding="utf-8",
    )
    retarget = Retargeter(source, Character(target, 30.0, "m"), path)
    assert retarget.map.pairs["mixamorig:Spine1"] == "b_spine1"
    assert retarget.map.how["mixamorig:Spine1"] == "map file"
    assert "mixamorig:LeftHandThumb1" in retarget.map.held
    assert "mixamorig:LeftHandThumb1" not in retarget.map.pairs


def test_the_written_map_reads_back_as_the_same_pairs(tmp_path):
    found = match_joints(SKELETONS["smplx"], SKELETONS["biped"])
    path = tmp_path / "map.yaml"
    path.write_text(found.to_yaml("smplx.npz", "biped.bvh"), encoding="utf-8")
    given = read_joint_map(path, SKELETONS["smplx"], SKELETONS["biped"])
    assert {t: s for t, s in given.items() if s is not None} == found.pairs
    assert {t for t, s in given.items() if s is None} == set(found.held)
    again = match_joints(SKELETONS["smplx"], SKELETONS["biped"], given)
    assert again.pairs == found.pairs


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        (
            "joints:\n  mixamorig:Hips: b_root\n  mixamorig:Hipz: b_root\n",
            3,
            "nearest: mixamorig:Hips",
        ),
        ("joints:\n  LeftArm: b_l_arm\n", 2, "nearest: mixamorig:LeftArm"),
        ("joints:\n  mixamorig:Hips: b_rot\n", 2, "source joint 'b_rot' is not in the source"),
        ("joints:\n  - a\n", 2, "expected a mapping"),
        ("joint:\n  a: b\n", 1, "unknown key 'joint'"),
        ("joints: {a: [\n", 2, "not YAML"),
    ],
)
def test_bad_maps_name_their_line(tmp_path, text, line, message):
    path = tmp_path / "map.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(JointMapError) as caught:
        read_joint_map(path, SKELETONS["genea"], SKELETONS["mixamo"], "m.bvh")
    assert f"map.yaml, line {line}:" in str(caught.value) and message in str(caught.value)
    assert "\n" not in str(caught.value)


def test_a_map_against_the_hierarchy_is_refused():
    with pytest.raises(RetargetError, match="is not below 'b_l_arm'"):
        match_joints(
            SKELETONS["genea"],
            SKELETONS["mixamo"],
            {"mixamorig:LeftArm": "b_l_arm", "mixamorig:LeftForeArm": "b_r_forearm"},
        )


def test_skeletons_with_nothing_in_common_are_refused():
    alien = Skeleton(
        ("qq", "zz"), np.array([-1, 0]), np.array([[0, 0, 0], [0, 1, 0.0]]),
        (("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"),
         ("Xrotation", "Yrotation", "Zrotation")),
    )  # fmt: skip
    with pytest.raises(RetargetError, match=r"no joint of the character .* give a map file"):
        Retargeter(SKELETONS["genea"], Character(alien, 30.0, "alien"))


def run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_the_command_retargets_and_writes_its_map(tmp_path, capsys):
    source = tmp_path / "genea.bvh"
    clip("genea", 45).to_bvh(source)
    char = tmp_path / "char.bvh"
    assert run(["synthetic", "--character", "mixamo", "--out", str(char)], capsys)[0] == 0
    out, mapped = tmp_path / "out.bvh", tmp_path / "map.yaml"
    code, stdout, stderr = run(
        ["retarget", str(source), "--to", str(char), "-o", str(out), "--write-map", str(mapped)],
        capsys,
    )
    assert code == 0, stderr
    assert f"wrote {out}: 63 joints, 45 frames at 30 fps" in stdout
    assert "52 of 63 joints follow the source" in stderr and "mean cosine 1.0000" in stderr
    assert read_bvh(out).skeleton == read_bvh(char).skeleton
    assert read_joint_map(mapped, read_bvh(source).skeleton, read_bvh(char).skeleton)
    # The map back in, edited: the thumb held.
    mapped.write_text(
        mapped.read_text().replace(
            "mixamorig:LeftHandThumb1: b_l_thumb1", "mixamorig:LeftHandThumb1: null"
        )
    )
    code, _, stderr = run(
        ["retarget", str(source), "--to", str(char), "--map", str(mapped), "-o", str(out)], capsys
    )
    assert code == 0 and "51 of 63 joints" in stderr


@pytest.mark.parametrize(
    ("make", "message"),
    [
        ("not_bvh", "char.bvh, line 1: expected 'HIERARCHY'"),
        ("bad_map", "map.yaml, line 2: target joint 'Nope' is not in char.bvh"),
        ("alien", "no joint of the character"),
    ],
)
def test_the_commands_refusals_are_one_line_and_write_nothing(tmp_path, capsys, make, message):
    source = tmp_path / "genea.bvh"
    clip("genea", 10).to_bvh(source)
    char, mapped, out = tmp_path / "char.bvh", tmp_path / "map.yaml", tmp_path / "out.bvh"
    out.write_text("already here")
    Motion(SKELETONS["mixamo"], SKELETONS["mixamo"].rest_channels()[None]).to_bvh(char)
    argv = ["retarget", str(source), "--to", str(char), "-o", str(out)]
    if make == "not_bvh":
        char.write_bytes(b"Kaydara FBX Binary  \x00\x1a\x00")
    elif make == "bad_map":
        mapped.write_text("joints:\n  Nope: b_root\n")
        argv += ["--map", str(mapped)]
    else:
        char.write_text(
            "HIERARCHY\nROOT qq\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n"
            " End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.04\n0 0 0\n"
        )
    code, stdout, stderr = run(argv, capsys)
    assert code == 1 and stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cospeech: error: ") and message in lines[0]
    assert out.read_text() == "already here"


def test_a_bvh_reader_error_for_a_target_that_is_not_bvh(tmp_path):
    path = tmp_path / "char.fbx"
    path.write_bytes(b"\x00\x01binary")
    with pytest.raises(BVHError, match=r"char\.fbx"):
        Character.read(path)


def test_motion_of_another_skeleton_and_unknown_offsets_are_refused():
    from cospeech.errors import MotionError
    from cospeech.motion.smplx import bvh_skeleton

    retarget = Retargeter(SKELETONS["genea"], character("mixamo"))
    with pytest.raises(MotionError, match="not on the skeleton this retargeter was made for"):
        retarget(clip("plain"))
    with pytest.raises(MotionError, match=r"offsets are unknown .* give the SMPL-X model file"):
        Retargeter(bvh_skeleton(None), character("mixamo"))  # SMPL-X without the model file


def test_biovision_names_are_not_taken_for_the_plain_scheme():
    # Hips, Neck, Head, LeftShoulder and LeftToe are plain names too, with another meaning.
    names, parents = ["Hips", "Chest", "Neck", "Head"], [-1, 0, 1, 2]
    offsets = [(0, 90, 0), (0, 20, 0), (0, 25, 0), (0, 10, 0)]
    limbs = [
        ("Collar", (3, 20, 0)), ("Shoulder", (12, 0, 0)), ("Elbow", (28, 0, 0)),
        ("Wrist", (25, 0, 0)), ("Hip", (9, -5, 0)), ("Knee", (0, -43, 0)),
        ("Ankle", (0, -42, 0)), ("Toe", (0, -6, 12)),
    ]  # fmt: skip
    for chain in (limbs[:4], limbs[4:]):  # arms, then legs: the file's depth-first order
        for side, x in (("Left", 1), ("Right", -1)):
            for k, (part, (a, b, c)) in enumerate(chain):
                top = 1 if part == "Collar" else 0
                parents.append(top if k == 0 else len(names) - 1)
                names.append(side + part)
                offsets.append((a * x, b, c))
    rotations = ("Yrotation", "Xrotation", "Zrotation")
    skeleton = Skeleton(
        tuple(names), np.array(parents), np.array(offsets, dtype=float),
        (("Xposition", "Yposition", "Zposition", *rotations),) + (rotations,) * (len(names) - 1),
    )  # fmt: skip
    found = find_roles(skeleton)
    roles = {r: names[j] for r, j in found.roles.items()}
    assert found.scheme == "auto" and roles["left_arm"] == "LeftShoulder"
    assert roles["right_shoulder"] == "RightCollar" and roles["left_leg"] == "LeftKnee"
    retarget = Retargeter(SKELETONS["genea"], Character(skeleton, 30.0, "biovision"))
    assert not retarget.map.held  # every joint follows


def test_a_character_whose_height_is_in_its_root_channels_stands_on_the_floor():
    # As Blender and Mixamo export: the root's OFFSET zero, its height in the position channels.
    target = SKELETONS["mixamo"]
    offsets = target.offsets.copy()
    offsets[0] = 0.0
    flat = Skeleton(target.names, target.parents, offsets, target.channels, target.end_sites)
    source = SKELETONS["genea"]
    motion = Motion(source, source.rest_channels()[None].repeat(2, 0))  # standing, feet at 0
    result = Retargeter(source, Character(flat, 30.0, "flat"))(motion)
    pos = joint_positions(result)[0]
    s_pos = joint_positions(motion)[0]
    assert s_pos[:, 1].min() == pytest.approx(0.0, abs=3.0)  # the source's feet on its floor
    assert pos[:, 1].min() == pytest.approx(s_pos[:, 1].min() * 0.97, abs=3.0)  # and these
    hips = pos[target.index("mixamorig:Hips")]
    assert hips[1] == pytest.approx(95.0 * 0.969, rel=0.02)


@pytest.mark.parametrize(
    ("text", "line", "message"),
    [
        ("joints:\n  mixamorig:Spine: b_spine0\n  mixamorig:Spine1: b_spine0\n", 3,
         "source joint 'b_spine0' is given to two target joints"),
        ("joints:\n  mixamorig:LeftArm: b_r_arm\n", 2,
         "follows 'b_r_arm', which is not below 'b_l_shoulder'"),
        ("joints:\n\n  mixamorig:Hips: b_l_wrist\n", 3,
         "mixamorig:Hips: b_l_wrist leaves 'mixamorig:Spine' (found: 'b_spine0') without"),
    ],
)  # fmt: skip
def test_pairs_of_a_map_against_the_hierarchies_name_their_line(tmp_path, text, line, message):
    path = tmp_path / "map.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(JointMapError) as caught:
        Retargeter(SKELETONS["genea"], character("mixamo"), path)
    assert f"map.yaml, line {line}: " in str(caught.value) and message in str(caught.value)


def test_a_python_map_with_a_typo_names_the_nearest_joint():
    with pytest.raises(RetargetError, match=r"target joint 'mixamorig:Hipz' .* mixamorig:Hips"):
        Retargeter(SKELETONS["genea"], character("mixamo"), {"mixamorig:Hipz": "b_root"})
