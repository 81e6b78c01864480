"""The ``cospeech`` command."""

from __future__ import annotations

import argparse
import contextlib
import gc
import re
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn, TextIO

from cospeech import __version__
from cospeech.errors import (
    ConfigError,
    CospeechError,
    GenerationOptionError,
    OutputError,
    Terminated,
    UsageError,
)
from cospeech.options import SEED, count, output_file, output_folder, real

if TYPE_CHECKING:  # the command imports its heavy parts only when it runs them
    from cospeech.generate import GenerationInput


#: ``--pcm`` of stream (cospeech.stream.PCM_FORMATS, which imports torch).
PCM_FORMAT_NAMES = ("f32le", "s16le")
#: ``--joints`` of evaluate and train-fgd (cospeech.metrics.positions.JOINT_SETS, and all).
JOINTS = ("all", "full", "upper")
#: ``--protocol`` of evaluate and train-fgd (cospeech.metrics.positions.PROTOCOLS).
PROTOCOLS = ("default", "genea2022")
# Speed histograms larger than this are a typo in --bin-width or --max-speed.
_MAX_BINS = 10**6


class _Parser(argparse.ArgumentParser):
    """Usage errors raised as :class:`UsageError` (one line at the boundary), not printed."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see {self.prog} --help)", prog=self.prog)


def _registries() -> dict[str, object]:
    from cospeech.features import FEATURES
    from cospeech.losses import LOSSES
    from cospeech.models import NETWORKS
    from cospeech.models.flow import SOLVERS
    from cospeech.motion.representations import REPRESENTATIONS
    from cospeech.nn.attention import ATTENTIONS

    return {
        "attention": ATTENTIONS,
        "feature": FEATURES,
        "loss": LOSSES,
        "network": NETWORKS,
        "representation": REPRESENTATIONS,
        "solver": SOLVERS,
    }


def _cmd_list(args: argparse.Namespace) -> int:
    if args.kind == "recipes":
        _print_recipes()
        return 0
    for kind, registry in _registries().items():
        if args.kind in (None, kind):
            print(f"{kind}: {', '.join(registry.names())}")  # type: ignore[attr-defined]
    if args.kind is None:
        print("recipes: " + ", ".join(_recipe_lines()))
    return 0


def _recipe_lines() -> dict[str, str]:
    """``{name: first line of its header comment}`` of the packaged recipes."""
    from cospeech.config import recipe_names, resolve_recipe

    lines = {}
    for name in recipe_names():
        head = []
        for line in resolve_recipe(name).read_text(encoding="utf-8").splitlines():
            if not line.startswith("#"):
                break
            head.append(line.lstrip("# ").strip())
        lines[name] = re.split(r"(?<=\.)\s+", " ".join(head), maxsplit=1)[0]  # first sentence
    return lines


def _print_recipes() -> None:
    lines = _recipe_lines()
    width = max(map(len, lines), default=0)
    for name, line in lines.items():
        print(f"{name.ljust(width)}  {line}")


def _cmd_bvh_info(args: argparse.Namespace) -> int:
    from cospeech.motion import read_bvh

    for path in args.files:
        m = read_bvh(path)
        sk = m.skeleton
        print(
            f"{path}: {sk.n_joints} joints, {sk.n_channels} channels, {m.n_frames} frames at "
            f"{m.fps:g} fps ({m.duration:.2f} s), root {sk.names[0]!r}"
        )
    return 0


def _cmd_preprocess(args: argparse.Namespace) -> int:
    from cospeech.config import load_config
    from cospeech.data.cache import default_cache, preprocess

    recipe = load_config(*(args.recipe or ["genea2022_fsh"]))
    if args.out is None:
        args.out = default_cache(Path(args.data), recipe)
    output_folder(args.out, "--out")
    summary = preprocess(
        args.data,
        args.out,
        recipe=recipe,
        word_vectors=args.word_vectors,
        splits=args.splits,
        workers=args.workers,
        max_mismatch=args.max_mismatch,
        progress=not args.quiet,
    )
    print(summary)
    if not summary.usable:
        print(f"cospeech preprocess: no clip made it into the cache {args.out}", file=sys.stderr)
        return 1
    print(f"cache: {args.out}")
    return 1 if args.strict and (summary.failed or summary.problems or summary.no_transcript) else 0


def _cmd_synthetic(args: argparse.Namespace) -> int:
    from cospeech.data.synthetic import write_synthetic_corpus, write_synthetic_dyadic_corpus

    output_folder(args.out, "--out")
    clips = {"trn": args.train, "val": args.val, "tst": args.test}
    write = write_synthetic_dyadic_corpus if args.dyadic else write_synthetic_corpus
    root = write(
        args.out,
        {k: v for k, v in clips.items() if v},
        args.seconds,
        args.speakers,
        args.seed,
        fps=args.fps,
    )
    kind = "dyadic recordings (GENEA 2023 layout)" if args.dyadic else "clips"
    print(f"wrote {sum(clips.values())} {kind} of {args.seconds:g} s at {args.fps:g} fps to {root}")
    return 0


def _generation_inputs(args: argparse.Namespace) -> tuple[list[GenerationInput], bool]:
    """The clips a ``generate`` call names, and whether the output is a folder."""
    from cospeech.errors import InputFileError
    from cospeech.generate import GenerationInput, dataset_inputs

    if args.data is not None:
        items, problems = dataset_inputs(args.data, args.split)
        for problem in problems:
            print(f"cospeech: warning: {problem}", file=sys.stderr)
        if not items:
            raise ConfigError(f"{args.data}: no clips in split {args.split!r}")
        return items, True
    if args.wav is None:
        raise ConfigError("generate: give --wav (a file or a folder) or --data with --split")
    wav = Path(args.wav)
    if wav.is_dir():
        wavs = sorted(wav.glob("*.wav"))
        if not wavs:
            raise InputFileError("no .wav files in this folder", wav)
        items = []
        for w in wavs:
            tsv = _beside(args.tsv, w.stem, "tsv")
            items.append(GenerationInput(w, tsv, args.speaker, interlocutor=_interlocutor(args, w)))
        return items, True
    if not wav.is_file():
        raise InputFileError("audio file not found", wav)
    return [GenerationInput(wav, args.tsv, args.speaker, interlocutor=_interlocutor(args))], False


def _beside(folder: str | None, stem: str, kind: str) -> Path | None:
    """``folder/stem.kind`` when it exists, else None."""
    path = None if folder is None else Path(folder) / f"{stem}.{kind}"
    return path if path is not None and path.is_file() else None


def _interlocutor(args: argparse.Namespace, wav: Path | None = None) -> GenerationInput | None:
    """The interlocutor's input from the --interlocutor-* options (per stem for folders)."""
    from cospeech.errors import InputFileError
    from cospeech.generate import GenerationInput

    if args.interlocutor_wav is None:
        if args.interlocutor_tsv or args.interlocutor_bvh:
            raise InputFileError("--interlocutor-tsv/--interlocutor-bvh need --interlocutor-wav")
        return None
    if wav is None:  # one clip: the options name files
        other = Path(args.interlocutor_wav)
        if not other.is_file():
            raise InputFileError("interlocutor audio file not found", other)
        tsv, bvh = args.interlocutor_tsv, args.interlocutor_bvh
    else:  # folders: the files with the main clip's stem
        found = _beside(args.interlocutor_wav, wav.stem, "wav")
        if found is None:
            raise InputFileError(f"no interlocutor audio {wav.stem}.wav", args.interlocutor_wav)
        other = found
        tsv = _beside(args.interlocutor_tsv, wav.stem, "tsv")
        bvh = _beside(args.interlocutor_bvh, wav.stem, "bvh")
    return GenerationInput(other, tsv, args.interlocutor_speaker, bvh=bvh)


def _cmd_generate(args: argparse.Namespace) -> int:
    from cospeech.checkpoint import local_path
    from cospeech.generate import Generator, torch_device

    local_path(args.checkpoint, "--checkpoint")  # a URL is refused before anything is read
    try:
        device = torch_device(args.device)
    except ConfigError as exc:
        raise UsageError(f"--{exc}") from exc
    for option in ("speaker", "interlocutor_speaker"):  # metadata ids (from 1) to indices
        given = getattr(args, f"{option}_id")
        if given is not None:
            setattr(args, option, given - 1)
    items, folder = _generation_inputs(args)
    out = Path(args.out)
    folder = folder or out.is_dir()
    if folder:
        output_folder(out, "-o/--out")
    else:
        output_file(out, "-o/--out")
    try:
        generator = Generator.from_checkpoint(
            args.checkpoint,
            word_vectors=args.word_vectors,
            device=device,
            batch_size=args.batch_size,
            prenet_dropout=False if args.no_dropout else None,
            seed=args.seed,
            **({"smoothing": None} if args.no_smoothing else {}),  # else the checkpoint's
            quantize=args.quantize,
            options=family_options(args),
            output_fps=args.fps,
        )
    except GenerationOptionError as exc:
        raise _option_usage(exc) from exc
    _check_speakers(args, generator.n_speakers)
    who = _speaker_note(args)
    if folder:
        written = generator.generate_to_folder(items, out, progress=not args.quiet)
        skipped = len(items) - len(written)
        note = f" ({skipped} already there, skipped)" if skipped else ""
        print(f"wrote {len(written)} BVH file(s) to {args.out}{note}; {who}")
        return 0
    motion = generator.generate_many(items)[0]
    motion.to_bvh(out)
    print(f"wrote {out}: {motion.n_frames} frames ({motion.duration:.2f} s); {who}")
    return 0


# Where a family's generation option lands on the namespace: apart from the command's own.
_FAMILY_DEST = "family_option_"


def add_family_options(parser: argparse.ArgumentParser) -> None:
    """Every registered family's generation options as flags, a group per family.

    A plugin's family offers its options the same way. An option of one name in several
    families is one flag (the first family's group, in alias order); a flag the command has
    already is the command's.
    """
    from cospeech.models import NETWORKS

    taken = set(parser._option_string_actions)
    for alias in NETWORKS.names():
        family = NETWORKS.get(alias)
        try:
            declared = family.declared_generation_options()
            defaults = family.generation_options()
        except TypeError as exc:  # a plugin's declaration that its generate() does not match
            warnings.warn(
                f"network {alias!r}: its generation options are not offered: {exc}", stacklevel=2
            )
            continue
        fresh = [o for o in declared if o.command_line and o.flag not in taken]
        if not fresh:
            continue
        group = parser.add_argument_group(
            f"{alias} family", "generation options of its checkpoints (default: the network's)"
        )
        for option in fresh:
            group.add_argument(
                option.flag,
                dest=_FAMILY_DEST + option.name,
                metavar=option.name.upper(),
                type=option.parse,
                help=option.help or f"(default: {defaults[option.name]!r})",
            )
            taken.add(option.flag)


def family_options(args: argparse.Namespace) -> dict[str, Any]:
    """The family generation options given on the command line, by name."""
    return {
        key.removeprefix(_FAMILY_DEST): value
        for key, value in vars(args).items()
        if key.startswith(_FAMILY_DEST) and value is not None
    }


def _flag(option: str) -> str:
    return "--" + option.replace("_", "-")  # as GenerationOption.flag


def _option_usage(exc: GenerationOptionError) -> UsageError:
    """A generation option the checkpoint's family refuses, named by its flag."""
    flag = "--no-dropout" if exc.option == "prenet_dropout" else _flag(exc.option)
    message = str(exc).removeprefix(f"{exc.option}: ")  # the flag names it already
    return UsageError(f"{flag}: {message}")


def _check_speakers(args: argparse.Namespace, n_speakers: int | None) -> None:
    """An index or id the checkpoint does not know is a usage error naming both conventions."""
    for option in ("speaker", "interlocutor_speaker"):
        index = getattr(args, option)
        if index is None or n_speakers is None or index < n_speakers:
            continue
        given = getattr(args, f"{option}_id")
        flag = "--" + option.replace("_", "-")
        shown = f"{flag}-id {given}" if given is not None else f"{flag} {index}"
        raise UsageError(
            f"{shown}: the checkpoint knows {n_speakers} speakers: indices 0..{n_speakers - 1} "
            f"with {flag}, or metadata ids 1..{n_speakers} with {flag}-id"
        )


def _speaker_note(args: argparse.Namespace) -> str:
    """Which speaker the output is of, in both conventions."""
    if args.data is not None:
        from cospeech.data.folder import FolderDataset

        if FolderDataset.is_layout(args.data):
            return "every clip speaker index 0 (a plain folder has no speaker metadata)"
        return "speakers from the dataset's metadata"
    if args.speaker is None:
        return "no speaker given (speaker features zero)"
    return f"speaker index {args.speaker} (metadata id {args.speaker + 1})"


def _cmd_stream(args: argparse.Namespace) -> int:
    from cospeech.checkpoint import local_path
    from cospeech.data.clip import audio_frame_count, load_audio
    from cospeech.generate import Generator, torch_device
    from cospeech.motion.bvh_stream import BVHStreamWriter
    from cospeech.stream import paced_chunks, pcm_chunks

    local_path(args.checkpoint, "--checkpoint")
    if args.speaker_id is not None:
        args.speaker = args.speaker_id - 1
    if args.realtime and args.wav is None:
        raise UsageError("--realtime paces a --wav file; standard input comes at its own pace")
    if args.rate is not None and args.wav is not None:
        raise UsageError("--rate is standard input's sample rate; a --wav file names its own")
    try:
        device = torch_device(args.device)
    except ConfigError as exc:
        raise UsageError(f"--{exc}") from exc
    out = None if args.out in (None, "-") else output_file(args.out, "-o/--out")
    try:
        generator = Generator.from_checkpoint(
            args.checkpoint, device=device, options=family_options(args)
        )
    except GenerationOptionError as exc:
        raise _option_usage(exc) from exc
    _check_speakers(args, generator.n_speakers)
    rate = generator.sample_rate
    if args.wav is None and args.rate is not None and args.rate != rate:
        raise UsageError(
            f"--rate {args.rate}: the checkpoint's features are at {rate} Hz; send PCM at that "
            f"rate (e.g. sox ... -r {rate}), or give a --wav file (resampled)"
        )
    stream = generator.open_stream(args.speaker, name=Path(args.wav).stem if args.wav else "stdin")
    chunk = max(1, round(args.chunk_ms / 1000 * rate))
    if args.wav is not None:
        audio, _ = load_audio(args.wav, rate)
        chunks = paced_chunks(audio, rate, chunk, args.realtime)
    else:
        chunks = pcm_chunks(sys.stdin.buffer, chunk, args.pcm)
    # What is loaded stays: a full collection of it would otherwise land in some chunk.
    gc.freeze()
    latency = 1000 * stream.lookahead_seconds
    if not args.quiet:
        print(
            f"streaming {args.wav or f'raw {args.pcm} PCM from standard input'} at {rate} Hz "
            f"in {args.chunk_ms:g}-ms chunks: algorithmic latency "
            f"{latency + args.chunk_ms:.0f} ms (look-ahead {latency:.0f} ms + a chunk); "
            f"{_speaker_note(args)}",
            file=sys.stderr,
        )
    skeleton = generator.representation.skeleton
    with contextlib.ExitStack() as files:
        if out is None:
            target = sys.stdout.buffer
        else:
            # Written in place, not renamed in at the end: between two writes it is a valid BVH
            # of the frames so far, for whatever reads it while it grows.
            try:
                target = files.enter_context(out.open("wb"))
            except OSError as exc:
                raise OutputError(f"cannot write: {exc.strerror or exc}", out) from exc
        writer = BVHStreamWriter(target, skeleton, 1.0 / stream.fps)
        stopped: BaseException | None = None
        try:
            try:
                for piece in chunks:
                    writer.write(stream.push(piece).channels)
            except (KeyboardInterrupt, Terminated) as exc:  # end with the frames so far, valid
                stopped = exc
            # Interrupted before a frame's worth of audio: the file ends with none.
            if stopped is None or audio_frame_count(stream.features.samples, rate):
                writer.write(stream.finish().channels)
        except CospeechError:
            if out is not None and not writer.frames:  # no file of a failed stream's header
                files.close()
                out.unlink(missing_ok=True)
            raise
        where = "standard output" if out is None else str(out)
    if not args.quiet or stopped is not None:
        print(
            f"{'interrupted: ' if stopped else ''}wrote {writer.frames} frames "
            f"({writer.frames / stream.fps:.2f} s) to {where}",
            file=sys.stderr,
        )
    if stopped is not None:
        raise stopped
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from cospeech.checkpoint import local_path

    local_path(args.checkpoint, "--checkpoint")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"-o/--out {out}: is a file; expected a folder (created if missing)")
    try:
        import onnx  # noqa: F401
        import onnxscript  # noqa: F401
    except ImportError:
        raise UsageError(
            "--format onnx needs the onnx extra: pip install 'cospeech[onnx]'"
        ) from None
    from cospeech.onnx import export_onnx

    start = time.perf_counter()
    meta = export_onnx(args.checkpoint, out)
    files = sorted(p.name for p in out.iterdir() if p.suffix in (".onnx", ".json", ".npz"))
    window = meta["window"]
    print(
        f"exported the {meta['family']} network to {out} in {time.perf_counter() - start:.0f} s: "
        f"{', '.join(files)}; attention window [t - {window['behind']}, t + {window['ahead']}]"
    )
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from cospeech.metrics import evaluate_folders

    given = [
        o
        for o, v in (
            ("--joints", args.joints),
            ("--bin-width", args.bin_width),
            ("--max-speed", args.max_speed),
        )
        if v is not None
    ]
    if args.protocol != "default" and given:
        what = (
            "its joints (the 58 of GENEA's bvh2npy.py)"
            if "--joints" in given
            else ("its histograms (calc_histogram.py's 0.05-wide bins up to 49)")
        )
        raise UsageError(
            f"{given[0]}: the {args.protocol} protocol fixes {what}; drop {', '.join(given)}"
        )
    options = {}
    if args.protocol == "default":
        bin_width = 2.5 if args.bin_width is None else args.bin_width
        max_speed = 250.0 if args.max_speed is None else args.max_speed
        if not 2 <= max_speed / bin_width <= _MAX_BINS:
            raise UsageError(
                f"--max-speed {max_speed:g} / --bin-width {bin_width:g} makes "
                f"{max_speed / bin_width:.3g} speed bins; expected 2 to {_MAX_BINS}"
            )
        options = {"bin_width": bin_width, "max_speed": max_speed}
    out = output_folder(args.out, "--out")
    report = evaluate_folders(
        args.generated,
        args.natural,
        audio=args.audio,
        fgd=args.fgd or (),
        joints=args.joints,
        progress=not args.quiet,
        protocol=args.protocol,
        **options,
    )
    print(report.table())
    for used in report.settings["fgd"]:
        seen = used["trained_on"]
        data = (
            f"{seen['clips']} clips of {seen['natural']}"
            if {"clips", "natural"} <= set(seen)
            else "unrecorded data (a file of cospeech 0.x before provenance)"
        )
        print(
            f"FGD {used['file']}: sha256 {used['sha256'][:16]}, {used['network']} network, "
            f"{used['window']}-frame windows, trained on {data} ({used['protocol']} positions)"
        )
    out.mkdir(parents=True, exist_ok=True)
    report.write_json(out / "metrics.json")
    report.write_csv(out / "metrics.csv")
    written = [out / "metrics.json", out / "metrics.csv"]
    if args.plots:
        from cospeech.render import plot_report

        written += plot_report(report, out)
    print(f"wrote {', '.join(str(w) for w in written)}")
    return 0


def _cmd_train_fgd(args: argparse.Namespace) -> int:
    from cospeech.metrics import load_folder, train_fgd_model

    output_file(args.out, "-o/--out")
    if args.protocol != "default" and args.joints is not None:
        raise UsageError(
            f"--joints: the {args.protocol} protocol fixes its joints (the 58 of GENEA's "
            "bvh2npy.py); drop --joints"
        )
    if args.network == "genea2022" and args.window < 12:
        raise UsageError(f"--window {args.window}: GENEA's FGD network needs 12 frames or more")
    natural = load_folder(
        args.natural, args.joints, progress=not args.quiet, protocol=args.protocol
    )
    model, loss = train_fgd_model(
        [s.positions for s in natural],
        natural[0].joints,
        window=args.window,
        stride=args.stride,
        fps=natural[0].fps,
        steps=args.steps,
        batch_size=args.batch_size,
        lr=args.lr,
        seed=args.seed,
        progress=not args.quiet,
        network=args.network,
        protocol=args.protocol,
        trained_on={
            "natural": str(Path(args.natural).resolve()),
            "clips": len(natural),
            "frames": sum(s.n_frames for s in natural),
        },
    )
    model.save(args.out)
    print(
        f"wrote {args.out}: {args.network} FGD network over {len(natural)} clips, "
        f"{len(model.joints)} joints ({args.protocol} positions), {args.window}-frame windows; "
        f"final training loss (normalised) {loss:.4f}"
    )
    return 0


def _cmd_render(args: argparse.Namespace) -> int:
    from cospeech.render import render_motion
    from cospeech.render.preview import FORMATS

    if Path(args.out).suffix.lower() not in FORMATS:
        raise UsageError(f"-o/--out {args.out}: expected a {', '.join(FORMATS)} file")
    output_file(args.out, "-o/--out")
    result = render_motion(
        args.out,
        args.motions,
        titles=args.titles,
        audio=args.audio,
        views=args.views,
        start=args.start,
        duration=args.duration,
        panel=args.panel,
        sheet_frames=args.frames,
        gif_fps=args.gif_fps,
    )
    h, w = result.size
    print(f"wrote {result.path}: {result.frames} frames, {w}x{h}")
    return 0


def _train_fgd_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="cospeech evaluate train-fgd",
        description="Train the motion autoencoder that defines FGD on a folder of natural BVH; "
        "the file it writes carries the window, joints and normalisation, for "
        "`cospeech evaluate --fgd FILE`.",
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks of input errors")
    p.add_argument("--natural", required=True, help="folder of natural BVH")
    p.add_argument("-o", "--out", required=True, help="the model file to write (e.g. fgd30.pt)")
    p.add_argument(
        "--network",
        default="cospeech",
        choices=("cospeech", "genea2022"),
        help="cospeech's autoencoder, or GENEA 2022's FGD embedding net (FGD/embedding_net.py) "
        "with its loss and optimiser (default: %(default)s)",
    )
    p.add_argument(
        "--protocol",
        default="default",
        choices=PROTOCOLS,
        help="positions to train on; evaluate with the same --protocol (default: %(default)s)",
    )
    p.add_argument("--joints", choices=JOINTS, help="joint set (default: all; default protocol)")
    p.add_argument(
        "--window", type=count(4, 10**4), default=30, help="frames per window (30, 60 or 90)"
    )
    p.add_argument(
        "--stride",
        type=count(1, 10**4),
        help="frames between windows (default 5; window / 2 for the genea2022 network)",
    )
    p.add_argument("--steps", type=count(1, 10**7), default=2000, help="training steps")
    p.add_argument("--batch-size", type=count(1, 2**16), default=64)
    p.add_argument(
        "--lr",
        type=real(0, 10, low_open=True),
        help="learning rate (default 1e-3; 5e-4 for the genea2022 network)",
    )
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_train_fgd)
    return p


def _cmd_demo(args: argparse.Namespace) -> int:
    from cospeech.demo import run_demo

    output_folder(args.out, "--out")
    run_demo(args.out, steps=args.steps, progress=not args.quiet, config=args.config)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``cospeech`` command."""
    parser = _Parser(
        prog="cospeech",
        description="Co-speech gesture generation: speech audio + transcript + speaker -> BVH.",
    )
    parser.add_argument("--version", action="version", version=f"cospeech {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of input errors")
    parser.add_argument(  # main() takes it off the line before parsing: here for --help
        "--import",
        metavar="MODULE",
        action="append",
        dest="imports",
        help="import a module (name, or .py file) that registers your own parts, before any "
        "command; repeatable, and accepted anywhere on the line. Installed packages register "
        "theirs through 'cospeech.parts' entry points, loaded always",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    p = sub.add_parser(
        "demo",
        help="train the tiny recipe on a synthetic corpus and generate BVH (no data needed)",
        description="The built-in default job: writes a small synthetic corpus, preprocesses "
        "it, trains the tiny recipe (or --config) on the CPU for a few minutes, generates BVH "
        "for a held-out clip and compares the held-out error with the mean pose's.",
    )
    p.add_argument("--out", default="cospeech-demo", help="output folder (default: %(default)s)")
    p.add_argument(
        "--config",
        default="tiny",
        help="the recipe trained (default: %(default)s; tiny_flow: the flow family)",
    )
    p.add_argument(
        "--steps", type=count(1, 10**7), default=None, help="training steps (default: the recipe's)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_demo)
    for name, what in (
        ("fit", "train a model (LightningCLI; e.g. --config genea2022_fsh --data.root DIR)"),
        ("validate", "validation loss of a checkpoint (LightningCLI)"),
        ("test", "test loss of a checkpoint (LightningCLI)"),
        ("predict", "run the model over the test split (LightningCLI)"),
    ):
        sub.add_parser(name, help=what, add_help=False)
    p = sub.add_parser(
        "generate",
        help="generate BVH from speech with a trained checkpoint",
        description="Generates motion for speech with a checkpoint of `cospeech fit`, which "
        "carries everything needed (features, statistics, representation, skeleton). One clip: "
        "--wav a.wav [--tsv a.tsv] [--speaker-id N] -o a.bvh. Many, batched: --wav DIR [--tsv DIR] "
        "-o OUTDIR, or --data ROOT --split tst -o OUTDIR (GENEA 2022 or 2023 layout, speakers "
        "from its metadata). Models with interlocutor features (genea2023_dyadic) also take the "
        "other party's --interlocutor-wav/-tsv/-bvh (files, or folders with the same stems). "
        "Files already in OUTDIR are skipped, so a rerun finishes an interrupted run.",
    )
    p.add_argument("--checkpoint", required=True, help="the .ckpt file")
    p.add_argument("--wav", help="speech audio file, or a folder of .wav files")
    p.add_argument("--tsv", help="its transcript (file, or folder of .tsv with the same stems)")
    who = p.add_mutually_exclusive_group()
    who.add_argument(
        "--speaker", type=count(0), help="zero-based speaker index (default: none); or:"
    )
    who.add_argument(
        "--speaker-id",
        type=count(1),
        help="the speaker id as GENEA metadata writes it, from 1 (index = id - 1)",
    )
    p.add_argument("--interlocutor-wav", help="the interlocutor's audio (file or folder)")
    p.add_argument("--interlocutor-tsv", help="the interlocutor's transcript (file or folder)")
    p.add_argument("--interlocutor-bvh", help="the interlocutor's motion (file or folder)")
    who = p.add_mutually_exclusive_group()
    who.add_argument("--interlocutor-speaker", type=count(0), help="its zero-based speaker index")
    who.add_argument("--interlocutor-speaker-id", type=count(1), help="its metadata id, from 1")
    p.add_argument("--data", help="a GENEA 2022- or 2023-layout dataset root instead of --wav")
    p.add_argument("--split", default="tst", help="its split (default: %(default)s)")
    p.add_argument("-o", "--out", required=True, help="output .bvh file, or folder")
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
    p.set_defaults(func=_cmd_generate)
    p = sub.add_parser(
        "export",
        help="export a checkpoint's network for other runtimes (ONNX)",
        description="Writes a Tacotron2-family checkpoint (the preset, realtime) as ONNX: "
        "encoder.onnx, decoder_step.onnx (one step, its state in and out, on the attention "
        "window), postnet.onnx, and beside them cospeech.json and arrays.npz (the feature "
        "pipeline and statistics, the representation and skeleton, the window rule), so a "
        "runtime without PyTorch can use them; cospeech.onnx.OnnxGenerator runs them. Needs "
        "the onnx extra: pip install 'cospeech[onnx]'.",
    )
    p.add_argument("--checkpoint", required=True, help="the .ckpt file")
    p.add_argument("--format", choices=["onnx"], default="onnx", help="(default: %(default)s)")
    p.add_argument("-o", "--out", required=True, help="output folder (created)")
    p.set_defaults(func=_cmd_export)
    p = sub.add_parser(
        "stream",
        help="live speech in, BVH frames out as they are decided (the realtime recipe's models)",
        description="Streams gestures from live speech with a checkpoint of a streaming network "
        "(cospeech fit --config realtime). Audio: raw PCM on standard input (mono, the "
        "checkpoint's sample rate, --pcm), e.g. `arecord -f S16_LE -r 44100 -c 1 | cospeech "
        "stream --checkpoint X`, or --wav FILE (played at real time with --realtime). Motion: BVH "
        "on standard output or -o FILE, frame by frame. A file is written in place with its "
        "frame count kept up to date, a valid BVH between two writes; a pipe gets the header "
        "without its Frames line, then a line per frame. Ctrl-C ends the stream with the "
        "frames so far.",
    )
    p.add_argument("--checkpoint", required=True, help="the .ckpt file (a streaming network)")
    p.add_argument("--wav", help="an audio file to stream instead of standard input")
    p.add_argument(
        "--realtime", action="store_true", help="feed --wav at the pace it would be heard"
    )
    p.add_argument("-o", "--out", help="output .bvh file (default: standard output)")
    who = p.add_mutually_exclusive_group()
    who.add_argument("--speaker", type=count(0), help="zero-based speaker index; or:")
    who.add_argument("--speaker-id", type=count(1), help="the GENEA metadata id, from 1")
    p.add_argument(
        "--chunk-ms",
        type=real(0, 10_000, low_open=True),
        default=100.0,
        help="audio per chunk, ms (default: %(default)s)",
    )
    p.add_argument(
        "--pcm",
        choices=sorted(PCM_FORMAT_NAMES),
        default="s16le",
        help="standard input's samples: little-endian int16 or float32 (default: %(default)s)",
    )
    p.add_argument(
        "--rate", type=count(1000, 384_000), help="standard input's sample rate (the checkpoint's)"
    )
    p.add_argument("--device", default="cpu", help="torch device (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no messages but errors")
    # What _check_speakers and _speaker_note read of generate's options.
    add_family_options(p)
    p.set_defaults(
        func=_cmd_stream, data=None, interlocutor_speaker=None, interlocutor_speaker_id=None
    )
    p = sub.add_parser(
        "evaluate",
        help="score generated BVH against natural BVH (jerk, Hellinger, FGD, beats, ...)",
        description="Scores a folder of generated BVH against a folder of natural BVH on global "
        "joint positions: average jerk and acceleration, speed-histogram Hellinger distance, "
        "FGD (with --fgd models from `cospeech evaluate train-fgd`), beat consistency (with "
        "--audio), diversity and, for clips with the same stem, per-joint error. Prints a table "
        "and writes metrics.json and metrics.csv to --out. "
        "`cospeech evaluate train-fgd --help` trains an FGD model.",
    )
    p.add_argument("--generated", required=True, help="folder of generated BVH")
    p.add_argument("--natural", required=True, help="folder of natural BVH")
    p.add_argument("--audio", help="folder of the speech (<stem>.wav), for beat consistency")
    p.add_argument("--fgd", nargs="+", action="extend", help="FGD model file(s)")
    p.add_argument(
        "--protocol",
        default="default",
        choices=PROTOCOLS,
        help="default: physically correct positions at the files' own rate, any skeleton; "
        "genea2022: GENEA 2022's official scripts (30 fps, their 58 joints and bone convention, "
        "velocity and acceleration histograms, CCA), to compare with GENEA 2022 tables",
    )
    p.add_argument("--joints", choices=JOINTS, help="joint set (default: all; default protocol)")
    p.add_argument("--out", default="evaluation", help="output folder (default: %(default)s)")
    p.add_argument("--plots", action="store_true", help="also speed-histogram, per-joint PNGs")
    p.add_argument(
        "--bin-width",
        type=real(0, 1e6, low_open=True),
        help="speed bin, units/s (default 2.5; default protocol)",
    )
    p.add_argument(
        "--max-speed",
        type=real(0, 1e7, low_open=True),
        help="last edge, units/s (default 250; default protocol)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_evaluate)
    p = sub.add_parser(
        "render",
        help="stick-figure preview of BVH: PNG sheet, GIF, or MP4 with the speech",
        description="Renders one or more BVH files side by side (e.g. generated and natural) as "
        "stick figures from the front and the side, headless. The output's suffix picks the "
        "format: .png (a contact sheet), .gif, .mp4 (with --audio muxed in).",
    )
    p.add_argument("motions", nargs="+", help="BVH files, one column each")
    p.add_argument("-o", "--out", required=True, help="output .png, .gif or .mp4")
    p.add_argument("--titles", nargs="+", help="a title per file (default: file stems)")
    p.add_argument("--audio", help="speech to mux into an MP4")
    p.add_argument(
        "--views", nargs="+", default=["front", "side"], choices=["front", "side", "top"]
    )
    p.add_argument("--start", type=real(0, 1e6), default=0.0, help="first second shown")
    p.add_argument(
        "--duration", type=real(0, 1e6, low_open=True), help="seconds shown (default: to the end)"
    )
    p.add_argument("--panel", type=count(32, 4096), help="pixels per panel (360; 240 for PNG)")
    p.add_argument("--frames", type=count(1, 1000), default=8, help="poses on a PNG sheet")
    p.add_argument(
        "--gif-fps", type=real(0, 120, low_open=True), default=15.0, help="GIF frame rate"
    )
    p.set_defaults(func=_cmd_render)
    p = sub.add_parser(
        "list", help="list the registered parts of each kind, and the packaged recipes"
    )
    p.add_argument(
        "kind",
        nargs="?",
        choices=[*sorted(_registries()), "recipes"],
        help="only this kind; `recipes`: each packaged recipe with its one-line summary",
    )
    p.set_defaults(func=_cmd_list)
    p = sub.add_parser("bvh-info", help="read BVH files and summarise them (checks they parse)")
    p.add_argument("files", nargs="+", help="BVH files")
    p.set_defaults(func=_cmd_bvh_info)
    p = sub.add_parser(
        "preprocess",
        help="build the feature/motion cache of a GENEA 2022-layout dataset",
        description="Extract features and motion matrices of every clip into a cache folder, "
        "in parallel; a rerun skips clips already cached with the same recipe and finishes an "
        "interrupted run. Bad clips are listed at the end.",
    )
    p.add_argument(
        "--data",
        required=True,
        help="dataset root (GENEA 2022 or 2023 layout, or a plain folder of name.wav + name.bvh)",
    )
    p.add_argument(
        "--out",
        help="cache folder (default: the one `cospeech fit --data.root` uses, "
        "<data>/.cospeech_cache/<key of features, representation and frame rate>)",
    )
    p.add_argument(
        "--recipe",
        "--config",
        dest="recipe",
        action="append",
        help="recipe name or YAML file; repeat to overlay (later ones win), as fit's --config "
        "(default: genea2022_fsh)",
    )
    p.add_argument("--word-vectors", help="fastText .vec or .bin file for the transcript")
    p.add_argument("--splits", nargs="+", help="splits to process (default: all)")
    p.add_argument(
        "--workers", type=count(0, 256), help="worker processes (default: up to 4; 0: none)"
    )
    p.add_argument(
        "--max-mismatch", type=real(0, 1e6), default=1.0, help="audio/motion length tolerance, s"
    )
    p.add_argument("--strict", action="store_true", help="exit 1 if any clip had a problem")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_preprocess)
    p = sub.add_parser(
        "synthetic",
        help="write a small learnable synthetic corpus in the GENEA 2022 layout (or 2023's)",
    )
    p.add_argument(
        "--dyadic",
        action="store_true",
        help="GENEA 2023's dyadic layout: a main agent that listens to an interlocutor",
    )
    p.add_argument("--out", required=True, help="destination folder")
    p.add_argument("--train", type=count(0, 10**4), default=6, help="training clips")
    p.add_argument("--val", type=count(0, 10**4), default=2, help="validation clips")
    p.add_argument("--test", type=count(0, 10**4), default=1, help="test clips (no motion)")
    p.add_argument("--seconds", type=real(1, 3600), default=20.0, help="length of each clip, s")
    p.add_argument("--speakers", type=count(1, 1000), default=3, help="number of speakers")
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument(
        "--fps", type=real(1, 1000), default=30.0, help="motion frame rate (default: %(default)s)"
    )
    p.set_defaults(func=_cmd_synthetic)
    return parser


def _take_imports(argv: list[str]) -> tuple[list[str], list[str]]:
    """``--import MODULE`` options (anywhere on the line) and the arguments without them."""
    modules: list[str] = []
    rest: list[str] = []
    it = iter(argv)
    for arg in it:
        if arg == "--import":
            value = next(it, None)
            if value is None or value.startswith("-"):
                raise UsageError("--import: expected a module name or a .py file after it")
            modules.append(value)
        elif arg.startswith("--import="):
            modules.append(arg.split("=", 1)[1])
        else:
            rest.append(arg)
    return modules, rest


def _load_plugins(modules: Sequence[str]) -> int:
    from cospeech.plugins import import_modules, load_entry_points

    load_entry_points()
    import_modules(modules)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (0 done, 1 failed, 2 usage, 130 Ctrl-C, 143 SIGTERM)."""
    given = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in given
    lightning = bool(given) and given[0] in ("fit", "validate", "test", "predict")
    prog = f"cospeech {given[0]}" if lightning else "cospeech"
    shown = warnings.showwarning
    warnings.showwarning = _warning_line  # cospeech's own warnings as one line, like errors
    # SIGTERM (a scheduler, `timeout`, `docker stop`) ends the command as Ctrl-C does, exit 143;
    # a handler an embedding program installed is left alone, as are all handlers when called
    # from a thread other than the main one (only the main thread may set them).
    terminate = threading.current_thread() is threading.main_thread()
    terminate = terminate and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    if terminate:
        signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        return _reporting(lambda: _run(given), debug, prog)
    finally:
        warnings.showwarning = shown
        if terminate:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated


_PACKAGE = str(Path(__file__).resolve().parent)
_DEFAULT_SHOWWARNING = warnings.showwarning


def _warning_line(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """``cospeech: warning: ...`` for warnings raised in cospeech; others as Python shows them."""
    if not str(Path(filename).resolve()).startswith(_PACKAGE):
        _DEFAULT_SHOWWARNING(message, category, filename, lineno, file, line)
        return
    print(f"cospeech: warning: {_one_line(message)}", file=sys.stderr if file is None else file)


def _run(given: list[str]) -> int:
    modules, argv = _take_imports([a for a in given if a != "--debug"])  # main() read it
    _load_plugins(modules)  # the user's parts first: recipes and checkpoints may name them
    if argv and argv[0] in ("fit", "validate", "test", "predict"):
        return _lightning(argv)
    if argv[:2] == ["evaluate", "train-fgd"]:
        args = _train_fgd_parser().parse_args(argv[2:])
    else:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 0
    return int(args.func(args))


def _lightning(argv: list[str]) -> int:
    # A recipe's dotted path is found in the current folder too, as `python -m` would.
    if "" not in sys.path and str(Path.cwd()) not in sys.path:
        sys.path.append(str(Path.cwd()))
    from cospeech.lit.aliases import argument_error_message
    from cospeech.lit.cli import run_lightning_cli

    try:
        run_lightning_cli(argv)
    except argparse.ArgumentError as exc:  # an option or config value: a usage error
        raise UsageError(argument_error_message(exc)) from exc
    except SystemExit as exc:
        # Lightning ends an interrupted run (after its clean-up: last.ckpt) with exit(1).
        if isinstance(exc.__context__, KeyboardInterrupt):
            raise KeyboardInterrupt from exc
        raise
    return 0


# What str.splitlines() breaks at, and other control characters: shown escaped, so that an
# error quoting a user's value ("\r", a newline in a file name) stays one line.
_CONTROL = re.compile("[\x00-\x1f\x7f\x85\u2028\u2029]")


def _one_line(text: object) -> str:
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], str(text))


def _reporting(command: Callable[[], int], debug: bool, prog: str) -> int:
    """The one boundary: what a user can cause ends in one line and an exit status.

    ``CospeechError`` (bad input, a failed write) prints ``prog: error: ...`` and gives 1, a
    :class:`UsageError` (an option) 2, an ``OSError`` that escaped with a file name 1, and
    Ctrl-C ``prog: interrupted`` and 130 (files are written atomically, so nothing is half
    done). ``--debug`` raises instead, for the traceback.
    """
    try:
        return command()
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        if debug:
            raise
        print(f"{prog}: terminated (SIGTERM)", file=sys.stderr)
        return 143
    except UsageError as exc:
        if debug:
            raise
        print(f"{exc.prog or prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except CospeechError as exc:
        if debug:
            raise
        print(f"{prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except OSError as exc:  # a system error outside cospeech's own checks: say where
        if debug:
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{prog}: error: {_one_line(f'{where}{exc.strerror or exc}')}", file=sys.stderr)
        return 1
    except MemoryError:
        if debug:
            raise
        print(
            f"{prog}: error: out of memory (an input or option far larger than expected?)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
