"""``cospeech generate``: BVH (or SMPL-X npz) for speech, with a checkpoint and nothing else."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from cospeech.cli.base import (
    Subparsers,
    add_family_options,
    add_speaker_options,
    device,
    load_generator,
    speaker_note,
)
from cospeech.cli.retarget import add_character_options, put_on_character
from cospeech.cli.transcribe import add_transcribe_options, transcriber_of
from cospeech.errors import ConfigError, InputFileError, UsageError
from cospeech.options import SEED, count, output_file, output_folder, real

if TYPE_CHECKING:  # the command imports its heavy parts only when it runs them
    from cospeech.inference import GenerationInput

__all__ = ["add_parser", "run"]


def add_parser(sub: Subparsers) -> None:
    """The ``generate`` command."""
    p = sub.add_parser(
        "generate",
        help="generate BVH from speech with a trained checkpoint",
        description="Generates motion for speech with a checkpoint of `cospeech fit`, which "
        "carries everything needed (features, statistics, representation, skeleton). One clip: "
        "--wav a.wav [--tsv a.tsv] [--speaker-id N] -o a.bvh. Many, batched: --wav DIR [--tsv DIR] "
        "-o OUTDIR, or --data ROOT --split tst -o OUTDIR (GENEA 2022 or 2023 layout, speakers "
        "from its metadata, or a plain folder of name.wav files). Models with interlocutor "
        "features (genea2023_dyadic) also take the other party's --interlocutor-wav/-tsv/-bvh "
        "(files, or folders with the same stems). Recordings without a transcript get one "
        "from the audio with --transcribe, kept beside the output (a.tsv beside a.bvh) for a "
        "rerun with --tsv. Files already in OUTDIR are skipped, so a rerun finishes an "
        "interrupted run.",
    )
    p.add_argument("--checkpoint", required=True, help="the .ckpt file")
    p.add_argument("--wav", help="speech audio file, or a folder of .wav files")
    p.add_argument("--tsv", help="its transcript (file, or folder of .tsv with the same stems)")
    add_transcribe_options(p)
    add_speaker_options(p, "zero-based speaker index (default: none); or:")
    p.add_argument("--interlocutor-wav", help="the interlocutor's audio (file or folder)")
    p.add_argument("--interlocutor-tsv", help="the interlocutor's transcript (file or folder)")
    p.add_argument("--interlocutor-bvh", help="the interlocutor's motion (file or folder)")
    who = p.add_mutually_exclusive_group()
    who.add_argument("--interlocutor-speaker", type=count(0), help="its zero-based speaker index")
    who.add_argument("--interlocutor-speaker-id", type=count(1), help="its metadata id, from 1")
    p.add_argument(
        "--data",
        help="a dataset root (GENEA 2022 or 2023 layout, a BEAT2 language folder, or a plain "
        "folder), not --wav",
    )
    p.add_argument("--split", help="its split (default: tst; test for a BEAT2 folder)")
    p.add_argument("-o", "--out", required=True, help="output .bvh or SMPL-X .npz file, or folder")
    p.add_argument(
        "--format",
        choices=("bvh", "npz"),
        help="what a folder gets: BVH, or SMPL-X npz (BEAT2's) for a model of SMPL-X motion "
        "(default: bvh; a file's suffix says it)",
    )
    p.add_argument(
        "--smplx-model",
        metavar="FILE",
        help="SMPL-X model file, for BVH of a model trained without one (default: "
        "$COSPEECH_SMPLX_MODEL)",
    )
    add_character_options(p)
    p.add_argument("--word-vectors", help="the .vec/.bin file, if the checkpoint only names it")
    p.add_argument("--device", default="cpu", help="torch device (default: %(default)s)")
    p.add_argument("--batch-size", type=count(1, 4096), default=16, help="clips decoded together")
    p.add_argument(
        "--seed", type=SEED, default=0, help="seed of generation (dropout; the flow's noise)"
    )
    p.add_argument(
        "--no-dropout", action="store_true", help="turn the prenets' inference dropout off"
    )
    p.add_argument(
        "--no-smoothing",
        action="store_true",
        help="skip the Savitzky-Golay smoothing (default: the checkpoint's, 9/3 in the preset)",
    )
    p.add_argument(
        "--quantize",
        choices=["int8"],
        help="int8 dynamic quantisation of the decoder (CPU; faster, slightly different output)",
    )
    p.add_argument(
        "--fps",
        type=real(0, 1000, low_open=True),  # motion.resample.MAX_FPS
        help="frame rate of the BVH written, resampled from the model's (default: the model's, "
        "as its checkpoint states; 30 in every packaged recipe)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_family_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech generate``; returns the exit status."""
    from cospeech.checkpoint import local_path
    from cospeech.motion.files import motion_suffix, prepare_output, write_motion

    local_path(args.checkpoint, "--checkpoint")  # a URL is refused before anything is read
    if args.transcribe is not None and args.tsv is not None:
        raise UsageError("--tsv and --transcribe: give the transcript or have it made, not both")
    on = device(args)
    for option in ("speaker", "interlocutor_speaker"):  # metadata ids (from 1) to indices
        given = getattr(args, f"{option}_id")
        if given is not None:
            setattr(args, option, given - 1)
    items, folder = _inputs(args)
    out = Path(args.out)
    folder = folder or out.is_dir()
    if folder:
        output_folder(out, "-o/--out")
        suffix = f".{args.format or 'bvh'}"
    else:
        output_file(out, "-o/--out")
        suffix = motion_suffix(out) if out.suffix else ".bvh"  # a bare name: BVH, as always
        if args.format is not None and f".{args.format}" != suffix:
            raise UsageError(f"--format {args.format} and -o {out.name}: a file's suffix says it")
    if args.character is not None and suffix != ".bvh":
        raise UsageError(f"--character writes the character's BVH, not {suffix}")
    generator = load_generator(
        args,
        on,
        word_vectors=args.word_vectors,
        batch_size=args.batch_size,
        prenet_dropout=False if args.no_dropout else None,
        seed=args.seed,
        **({"smoothing": None} if args.no_smoothing else {}),  # else the checkpoint's
        quantize=args.quantize,
        output_fps=args.fps,
    )
    prepare_output(generator.codec.representation, suffix, args.smplx_model)  # before generating
    put_on_character(args, generator.codec, args.quiet)
    if args.transcribe is not None:
        items = _transcribed(args, items, generator.codec.pipeline.reads_transcript, folder)
    who = speaker_note(args)
    if folder:
        written = generator.generate_to_folder(items, out, not args.quiet, suffix)
        skipped = len(items) - len(written)
        note = f" ({skipped} already there, skipped)" if skipped else ""
        kind = "BVH" if suffix == ".bvh" else "SMPL-X npz"
        print(f"wrote {len(written)} {kind} file(s) to {args.out}{note}; {who}")
        return 0
    motion = generator.generate_many(items)[0]
    if suffix == ".npz":
        write_motion(motion, out)
    else:
        motion.to_bvh(out)  # its offsets known: prepare_output saw to them
    print(f"wrote {out}: {motion.n_frames} frames ({motion.duration:.2f} s); {who}")
    return 0


def _transcribed(
    args: argparse.Namespace, items: list[GenerationInput], reads: bool, folder: bool
) -> list[GenerationInput]:
    """``--transcribe``: the inputs without a transcript given one, written beside the output."""
    from cospeech.transcribe import transcribe_inputs

    if not reads:
        print(
            "cospeech: warning: this model reads no transcript; --transcribe is not needed",
            file=sys.stderr,
        )
        return items
    out = Path(args.out)
    if folder:
        out.mkdir(parents=True, exist_ok=True)
    transcriber = transcriber_of(args.transcribe, args.transcribe_model)

    def where(item: GenerationInput) -> Path:
        return out / f"{item.label}.tsv" if folder else out.with_suffix(".tsv")

    todo = [item for item in items if item.tsv is None]
    kept = sum(where(item).is_file() for item in todo)  # an earlier run's, perhaps corrected
    done = transcribe_inputs(
        items, transcriber, where, reuse=True, progress=not args.quiet and folder
    )
    if todo:
        place = args.out if folder else where(todo[0])
        what = f"{len(todo) - kept} made ({transcriber.name})"
        if kept:
            what += f", {kept} already there and used (remove to transcribe again)"
        print(f"transcripts in {place}: {what}")
    return done


# Where a family's generation option lands on the namespace: apart from the command's own.
_FAMILY_DEST = "family_option_"


def _inputs(args: argparse.Namespace) -> tuple[list[GenerationInput], bool]:
    """The clips the options name (the library finds them), and whether the output is a folder."""
    from cospeech.inference import Interlocutor, dataset_inputs, speech_inputs

    if args.data is not None:
        from cospeech.data.beat2 import Beat2Dataset

        if args.split is None:
            args.split = "test" if Beat2Dataset.is_layout(args.data) else "tst"
        items, problems = dataset_inputs(args.data, args.split)
        for problem in problems:
            print(f"cospeech: warning: {problem}", file=sys.stderr)
        if not items:
            raise ConfigError(f"{args.data}: no clips in split {args.split!r}")
        return items, True
    if args.wav is None:
        raise ConfigError("generate: give --wav (a file or a folder) or --data with --split")
    interlocutor = None
    if args.interlocutor_wav is not None:
        interlocutor = Interlocutor(
            args.interlocutor_wav, args.interlocutor_tsv, args.interlocutor_bvh,
            args.interlocutor_speaker,
        )  # fmt: skip
    elif args.interlocutor_tsv or args.interlocutor_bvh:
        raise InputFileError("--interlocutor-tsv/--interlocutor-bvh need --interlocutor-wav")
    return speech_inputs(args.wav, args.tsv, args.speaker, interlocutor)
