"""``cospeech stream``: live speech in, BVH frames out as they are decided."""

from __future__ import annotations

import argparse
import contextlib
import gc
import sys
from pathlib import Path

from cospeech.cli.base import (
    Subparsers,
    add_family_options,
    add_speaker_options,
    device,
    load_generator,
    speaker_note,
)
from cospeech.cli.retarget import add_character_options, put_on_character
from cospeech.errors import (
    CospeechError,
    OutputError,
    Terminated,
    UsageError,
)
from cospeech.options import count, output_file, real

__all__ = ["PCM_FORMAT_NAMES", "add_parser", "run"]

#: ``--pcm`` (cospeech.stream.PCM_FORMATS, which imports torch).
PCM_FORMAT_NAMES = ("f32le", "s16le")


def add_parser(sub: Subparsers) -> None:
    """The ``stream`` command."""
    p = sub.add_parser(
        "stream",
        help="live speech in, BVH frames out as they are decided (the realtime recipe's models)",
        description="Streams gestures from live speech with a checkpoint of a streaming network "
        "(cospeech fit --config realtime). Audio: raw PCM on standard input (mono, the "
        "checkpoint's sample rate, --pcm), e.g. `arecord -f S16_LE -r 44100 -c 1 | cospeech "
        "stream --checkpoint X`, or --wav FILE (played at real time with --realtime). Motion: BVH "
        "on standard output or -o FILE, frame by frame (on your own skeleton with --character). "
        "A file is written in place with its "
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
    add_speaker_options(p, "zero-based speaker index; or:")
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
    add_character_options(p)
    p.add_argument("--device", default="cpu", help="torch device (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no messages but errors")
    add_family_options(p)
    # What check_speakers and speaker_note read of generate's options.
    p.set_defaults(func=run, data=None, interlocutor_speaker=None, interlocutor_speaker_id=None)


def run(args: argparse.Namespace) -> int:
    """Runs ``cospeech stream``; returns the exit status."""
    from cospeech.checkpoint import local_path
    from cospeech.data.clip import audio_frame_count, load_audio
    from cospeech.motion.bvh_stream import BVHStreamWriter
    from cospeech.stream import paced_chunks, pcm_chunks

    local_path(args.checkpoint, "--checkpoint")
    if args.speaker_id is not None:
        args.speaker = args.speaker_id - 1
    if args.realtime and args.wav is None:
        raise UsageError("--realtime paces a --wav file; standard input comes at its own pace")
    if args.rate is not None and args.wav is not None:
        raise UsageError("--rate is standard input's sample rate; a --wav file names its own")
    on = device(args)
    out = None if args.out in (None, "-") else output_file(args.out, "-o/--out")
    generator = load_generator(args, on)
    put_on_character(args, generator.codec, args.quiet)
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
            f"{speaker_note(args)}",
            file=sys.stderr,
        )
    skeleton = stream.skeleton
    if stream.retarget is not None and not args.quiet:
        from cospeech.motion.resample import same_rate

        character = stream.retarget.retargeter.character
        if not same_rate(character.fps, stream.fps):
            print(
                f"{character.name} is at {round(character.fps, 2):g} fps; a stream keeps the "
                f"model's "
                f"{stream.fps:g} fps, each frame written as it is decided",
                file=sys.stderr,
            )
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
