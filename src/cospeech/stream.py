"""``MotionStream``: live speech in, motion frames out as soon as they are decided.

::

    generator = Generator.from_checkpoint("realtime.ckpt")
    stream = generator.open_stream(speaker=0)
    for chunk in microphone():           # float samples at generator.sample_rate
        motion = stream.push(chunk)      # the frames this chunk decided (maybe none)
        avatar.play(motion.channels)
    avatar.play(stream.finish().channels)

The features (:class:`~cospeech.features.FeatureStream`), the network
(:meth:`~cospeech.models.GestureNetwork.stream`) and the smoothing
(:class:`~cospeech.motion.postprocess.SavgolStream`) each carry their state from chunk to
chunk, so the frames are :meth:`Generator.generate`'s on the whole recording, to rounding.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Mapping
from os import PathLike
from typing import TYPE_CHECKING, BinaryIO

import numpy as np
import torch
from numpy.typing import NDArray

from cospeech.errors import GenerationError
from cospeech.features.streaming import FeatureStream
from cospeech.inference import MotionCodec
from cospeech.models import NetworkStream
from cospeech.motion import Motion, Skeleton
from cospeech.motion.postprocess import SavgolStream

if TYPE_CHECKING:
    from cospeech.motion.retarget import Character, RetargetStream

__all__ = ["PCM_FORMATS", "MotionStream", "paced_chunks", "pcm_chunks"]


class MotionStream:
    """One live recording through a streaming network.

    Args:
        codec: The model's codec (:class:`~cospeech.inference.MotionCodec`): features in,
            motion out, with its checks.
        network: The network's stream (:meth:`~cospeech.models.GestureNetwork.stream`).
        speaker: Zero-based speaker index, or None.
        name: For messages.
        device: Where the network runs.
        character: A character (its BVH file, or a loaded
            :class:`~cospeech.motion.retarget.Character`) to put the frames on as they are
            decided, at the model's rate; None for the codec's (:meth:`MotionCodec.put_on
            <cospeech.inference.MotionCodec.put_on>`), if any.
        joint_map: Its joint pairs replacing the ones found, or a YAML map file of them.

    Raises:
        FeatureError: A feature needs the whole recording (a transcript, Praat's pitch).
        GenerationError: The codec resamples its output (a stream gives the model's rate).
    """

    def __init__(
        self,
        codec: MotionCodec,
        network: NetworkStream,
        speaker: int | None = None,
        name: str = "stream",
        device: str | torch.device = "cpu",
        character: Character | str | PathLike[str] | None = None,
        joint_map: Mapping[str, str | None] | str | PathLike[str] | None = None,
    ) -> None:
        if codec.output_fps is not None:
            raise GenerationError(
                f"output fps {codec.output_fps:g}: a stream gives its frames at the model's "
                f"{codec.fps:g} fps, as each is decided; resample the recording afterwards"
            )
        self.codec = codec
        self.network = network
        self.device = torch.device(device)
        self.features = FeatureStream(
            codec.pipeline, codec.stats, codec.sample_rate, speaker, fps=codec.fps, name=name
        )
        self.smoothing = None if codec.smoothing is None else SavgolStream(*codec.smoothing)
        self.fps = self.features.fps
        self.name = name
        retargeter = codec.retargeter
        if character is not None:
            from cospeech.motion.retarget import Retargeter

            retargeter = Retargeter(codec.representation.skeleton, character, joint_map, fps=0)
        self.retarget: RetargetStream | None = None if retargeter is None else retargeter.stream()

    @property
    def skeleton(self) -> Skeleton:
        """The skeleton of the frames: the character's, or the model's."""
        if self.retarget is not None:
            return self.retarget.retargeter.target
        return self.codec.representation.skeleton

    @property
    def lookahead_seconds(self) -> float:
        """Seconds of audio past a frame's time that deciding it waits for.

        The features' window, the network's look-ahead and the smoothing's; the algorithmic
        latency is this plus a chunk.
        """
        network = self.network.lookahead_frames
        smoothing = 0 if self.smoothing is None else self.smoothing.half
        return self.features.lookahead_seconds + (network + smoothing) / self.fps

    def push(self, audio: NDArray[np.floating]) -> Motion:
        """Feeds samples (mono, the codec's rate); returns the motion frames now decided."""
        return self._motion(self._poses(self.features.push(audio)), final=False)

    def finish(self) -> Motion:
        """The frames left at the end of the recording."""
        poses = self._poses(self.features.finish())
        with torch.no_grad():
            rest = self.network.finish().float().cpu().numpy()
        return self._motion(np.concatenate([poses, rest]), final=True)

    def _poses(self, features: NDArray[np.float32]) -> NDArray[np.float32]:
        if not len(features):
            return np.zeros((0, self.codec.out_dim), np.float32)
        with torch.no_grad():
            out = self.network.push(torch.from_numpy(features).to(self.device))
        return out.float().cpu().numpy()

    def _motion(self, poses: NDArray[np.float32], final: bool) -> Motion:
        data = self.codec.unnormalized(poses, self.name)
        if self.smoothing is not None:
            smoothed = [self.smoothing.push(data)] if len(data) else []
            if final:
                smoothed.append(self.smoothing.finish())
            data = np.concatenate(smoothed).reshape(-1, self.codec.out_dim) if smoothed else data
        motion = self.codec.decode(data)
        return motion if self.retarget is None else self.retarget.push(motion)


#: Raw PCM sample formats ``cospeech stream`` reads: name -> numpy dtype and full scale.
PCM_FORMATS: dict[str, tuple[str, float]] = {"s16le": ("<i2", 32768.0), "f32le": ("<f4", 1.0)}


def pcm_chunks(
    source: BinaryIO, chunk_samples: int, pcm: str = "s16le"
) -> Iterator[NDArray[np.float32]]:
    """Mono float samples from raw PCM on ``source`` as it arrives, up to ``chunk_samples`` each.

    Reads what the pipe has (``read1``), so a live source is passed on at once; a sample split
    across reads waits for its other bytes.

    Args:
        source: A binary stream (standard input's ``buffer``).
        chunk_samples: Most samples per chunk.
        pcm: A :data:`PCM_FORMATS` name.
    """
    dtype, scale = PCM_FORMATS[pcm]
    width = np.dtype(dtype).itemsize
    read = getattr(source, "read1", source.read)
    rest = b""
    while True:
        data = read(chunk_samples * width)
        if not data:
            return
        data = rest + data
        whole = len(data) - len(data) % width
        rest = data[whole:]
        if whole:
            yield (np.frombuffer(data[:whole], dtype=dtype) / scale).astype(np.float32)


def paced_chunks(
    audio: NDArray[np.float32], sample_rate: int, chunk_samples: int, realtime: bool
) -> Iterator[NDArray[np.float32]]:
    """``audio`` in chunks of ``chunk_samples``; with ``realtime``, each when it would be heard."""
    start = time.monotonic()
    for i in range(0, len(audio), chunk_samples):
        if realtime:  # chunk i is complete at (i + chunk) / rate seconds into the playback
            due = start + min(i + chunk_samples, len(audio)) / sample_rate
            time.sleep(max(0.0, due - time.monotonic()))
        yield audio[i : i + chunk_samples]
