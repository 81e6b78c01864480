"""Generate BVH for a folder of speech with a trained checkpoint, in batches.

    python examples/generate_folder.py last.ckpt speech/ generated/ --tsv transcripts/ --speaker 3

The same as ``cospeech generate --checkpoint last.ckpt --wav speech/ --tsv transcripts/ -o
generated/``, through the same input discovery (``cospeech.inference.speech_inputs``: the
``.wav`` files of the folder, each with the transcript of its stem where there is one); this
shows the Python API.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cospeech import Generator
from cospeech.inference import speech_inputs


def main(argv: list[str] | None = None) -> list[Path]:
    """Writes ``<out>/<stem>.bvh`` per ``.wav``; returns the files written."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("wav_dir", type=Path)
    parser.add_argument("out_dir", type=Path)
    parser.add_argument("--tsv", type=Path, help="folder of transcripts with the same stems")
    parser.add_argument("--speaker", type=int, help="zero-based speaker index")
    parser.add_argument("--batch-size", type=int, default=16)
    args = parser.parse_args(argv)

    generator = Generator.from_checkpoint(args.checkpoint, batch_size=args.batch_size)
    items, _ = speech_inputs(args.wav_dir, args.tsv, args.speaker)
    written = generator.generate_to_folder(items, args.out_dir)
    print(f"wrote {len(written)} file(s) to {args.out_dir}")
    return written


if __name__ == "__main__":
    main()
