"""Features: speech (log-mel, MFCC, prosody), transcript (word vectors, flags), speaker.

Registered extractors: ``log_mel``, ``mfcc``, ``prosody``, ``transcript``, ``speaker``,
``frame_prosody`` (per-frame prosody, streamable), the
batched torch versions ``log_mel_torch``, ``mfcc_torch``, and for dyadic recordings
``interlocutor`` (any extractor over the other party's clip) and ``interlocutor_motion``. Add one by
subclassing :class:`FeatureExtractor` and decorating it with ``@FEATURES.register(name)``.
"""

from cospeech.features.audio import LogMelExtractor, MFCCExtractor
from cospeech.features.base import FEATURES, FeatureError, FeatureExtractor, StreamableExtractor
from cospeech.features.frame_prosody import FrameProsodyExtractor
from cospeech.features.interlocutor import InterlocutorFeatures, InterlocutorMotion
from cospeech.features.pipeline import FeatureMatrix, FeaturePipeline, FeatureStats
from cospeech.features.prosody import ProsodyExtractor
from cospeech.features.speaker import SpeakerExtractor
from cospeech.features.streaming import FeatureStream
from cospeech.features.text import TranscriptExtractor, clean_token
from cospeech.features.torch_spectral import TorchLogMelExtractor, TorchMFCCExtractor
from cospeech.features.word_vectors import WordVectors

__all__ = [
    "FEATURES",
    "FeatureError",
    "FeatureExtractor",
    "FeatureMatrix",
    "FeaturePipeline",
    "FeatureStats",
    "FeatureStream",
    "FrameProsodyExtractor",
    "InterlocutorFeatures",
    "InterlocutorMotion",
    "LogMelExtractor",
    "MFCCExtractor",
    "ProsodyExtractor",
    "SpeakerExtractor",
    "StreamableExtractor",
    "TorchLogMelExtractor",
    "TorchMFCCExtractor",
    "TranscriptExtractor",
    "WordVectors",
    "clean_token",
]
