"""``cospeech retarget``: motion put on the user's own character's BVH skeleton."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from cospeech.cli.base import Subparsers
from cospeech.errors import InputFileError, UsageError
from cospeech.options import count, output_file, real

if TYPE_CHECKING:
    from cospeech.inference import MotionCodec
    from cospeech.motion.retarget import JointMap

__all__ = ["add_character_options", "add_parser", "character_report", "put_on_character", "run"]


def add_character_options(parser: argparse.ArgumentParser, required: bool = False) -> None:
    """``--character``/``--to``, ``--map`` and ``--rest-frame``, as retarget and generate take."""
    flags = ("--to",) if required else ("--character",)
    parser.add_argument(
        *flags,
        dest="character",
        metavar="CHARACTER.bvh",
        required=required,
        help="the character's BVH skeleton: its hierarchy and rest pose (its motion is not used)",
    )
    parser.add_argument(
        "--map",
        metavar="MAP.yaml",
        help="joint pairs replacing the ones found (joints: {target joint: source joint or "
        "null}); `cospeech retarget ... --write-map` writes the one it found",
    )
    parser.add_argument(
        "--rest-frame",
        type=count(0),
        metavar="N",
        help="take frame N of the character file as its rest pose instead of its zero pose "
        "(for skeletons whose zero pose lies along one axis, as LAFAN1's)",
    )


def add_parser(sub: Subparsers) -> None:
    """The ``retarget`` command."""
    p = sub.add_parser(
        "retarget",
        help="put motion on your own character's BVH skeleton (Mixamo, Biped, CMU, ...)",
        description="Retargets IN (a BVH, or SMPL-X .npz with the model file) onto the "
        "skeleton of CHARACTER.bvh: joints paired by naming scheme (GENEA, SMPL-X, Mixamo, 3ds "
        "Max Biped, plain Hips/Spine/LeftArm) or by the words of their names, spines and necks "
        "by their place along the chain; each paired bone points where the source's does, "
        "from the character's own rest pose; unpaired joints hold their rest pose. The root "
        "moves scaled by the hip heights. Written at the character file's frame rate unless "
        "--fps. Prints what was paired, held and dropped, and how closely the bones agree.",
    )
    p.add_argument("input", help="the motion: a .bvh file, or an SMPL-X .npz")
    add_character_options(p, required=True)
    p.add_argument("-o", "--out", help="the .bvh file to write")
    p.add_argument(
        "--write-map",
        metavar="MAP.yaml",
        help="also write the joint map used, to edit and pass back with --map",
    )
    p.add_argument(
        "--fps",
        type=real(0, 1000, low_open=True),
        help="frame rate of the BVH written (default: the character file's)",
    )
    p.add_argument(
        "--scale",
        type=real(0, 1e6, low_open=True),
        help="character units per source unit for the root's movement (default: the ratio of "
        "the hip heights)",
    )
    p.add_argument(
        "--smplx-model", metavar="FILE", help="SMPL-X model file, for an .npz input's skeleton"
    )
    p.add_argument("--quiet", action="store_true", help="no report")
    p.set_defaults(func=run)


def character_report(joint_map: JointMap, character: str, limit: int = 8) -> list[str]:
    """What a joint map paired, held and dropped, a line each, names shortened to ``limit``."""

    def names(items: list[str]) -> str:
        shown = ", ".join(items[:limit])
        return shown + (f", ... ({len(items) - limit} more)" if len(items) > limit else "")

    held = list(joint_map.held)
    lines = [
        f"{character}: {len(joint_map.pairs)} of {len(joint_map.joints)} joints follow the "
        f"source (names: source {joint_map.schemes[0]}, character {joint_map.schemes[1]})"
    ]
    if held:
        lines.append(f"held at rest ({len(held)}): {names(held)}")
    if joint_map.dropped:
        lines.append(
            f"source joints dropped ({len(joint_map.dropped)}): {names(list(joint_map.dropped))}"
        )
    return lines


def put_on_character(args: argparse.Namespace, codec: MotionCodec, quiet: bool) -> None:
    """Puts the codec's motion on ``--character`` (if given), reporting the map unless quiet."""
    from cospeech.motion.retarget import Character

    if args.character is None:
        if args.map is not None or args.rest_frame is not None:
            raise UsageError("--map and --rest-frame go with --character")
        return
    character = Character.read(args.character, args.rest_frame)
    retargeter = codec.put_on(character, args.map)
    if not quiet:
        for line in character_report(retargeter.map, character.name):
            print(line, file=sys.stderr)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech retarget``; returns the exit status."""
    import numpy as np

    from cospeech.atomic import atomic_path
    from cospeech.motion.files import read_motion
    from cospeech.motion.resample import resample, same_rate
    from cospeech.motion.retarget import Character, Retargeter

    if args.out is None and args.write_map is None:
        raise UsageError("retarget: give -o OUT.bvh (and/or --write-map MAP.yaml)")
    for option, given in (("IN", args.input), ("--to", args.character), ("--map", args.map)):
        if given is not None and not Path(given).is_file():
            raise InputFileError(f"{option} {given}: no such file")
    if args.out is not None and Path(args.out).suffix.lower() != ".bvh":
        raise UsageError(f"-o {args.out}: a character's motion is written as .bvh")
    out = None if args.out is None else output_file(args.out, "-o/--out")
    written_map = None if args.write_map is None else output_file(args.write_map, "--write-map")
    motion = read_motion(args.input, args.smplx_model)
    if not np.isfinite(motion.skeleton.offsets).all():
        raise InputFileError(
            "SMPL-X motion: its skeleton's offsets come from the SMPL-X model file; give "
            "--smplx-model FILE (or $COSPEECH_SMPLX_MODEL)",
            args.input,
        )
    character = Character.read(args.character, args.rest_frame)
    retarget = Retargeter(motion.skeleton, character, args.map, fps=0, scale=args.scale)
    result = retarget(motion)
    agreement = retarget.agreement(motion, result)
    fps = character.fps if args.fps is None else args.fps
    if not same_rate(fps, result.fps):
        result = resample(result, fps)
    if written_map is not None:
        text = retarget.map.to_yaml(Path(args.input).name, character.name)
        with atomic_path(written_map) as tmp:
            tmp.write_text(text, encoding="utf-8")
    if out is not None:
        result.to_bvh(out)
    if not args.quiet:
        for line in character_report(retarget.map, character.name):
            print(line, file=sys.stderr)
        worst, low = agreement.worst
        branches = agreement.branches_mean
        off_chain = "" if branches != branches else f"; branches off the chains {branches:.4f}"
        print(
            f"bone directions: mean cosine {agreement.mean:.4f} over {len(agreement.bones)} bones "
            f"(least {low:.4f}, {worst}){off_chain}; root movement scaled by {retarget.scale:.4g}",
            file=sys.stderr,
        )
        if not retarget.has_root_motion:
            print(
                "the character has no position channels: its root stays in place", file=sys.stderr
            )
    if written_map is not None:
        print(f"wrote {written_map}: the joint map")
    if out is not None:
        print(
            f"wrote {out}: {result.skeleton.n_joints} joints, {result.n_frames} frames at "
            f"{round(result.fps, 2):g} fps"  # a six-decimal frame time's rate, as meant
        )
    return 0
