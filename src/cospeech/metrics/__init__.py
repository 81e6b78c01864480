"""Objective metrics of generated gestures, on global joint positions.

Jerk and acceleration (GENEA's definitions), speed histograms and their Hellinger distance,
Fréchet Gesture Distance with a trainable autoencoder, beat consistency, diversity and per-joint
error; :func:`evaluate_folders` computes them all for ``cospeech evaluate``, by the ``"default"``
protocol or by GENEA 2022's official scripts (``"genea2022"``, :mod:`cospeech.metrics.genea2022`).
"""

from cospeech.metrics.beats import audio_onsets, beat_consistency, motion_beats
from cospeech.metrics.diversity import average_pairwise_distance, joint_mae, l1_diversity
from cospeech.metrics.evaluate import (
    EvaluationReport,
    Stat,
    evaluate,
    evaluate_folders,
    fgd_provenance,
)
from cospeech.metrics.fgd import (
    FGDModel,
    file_digest,
    frechet_distance,
    frechet_gesture_distance,
    motion_windows,
    train_fgd_model,
)
from cospeech.metrics.fgd_networks import (
    FGD_NETWORKS,
    FGDNetwork,
    GeneaEmbeddingNet,
    MotionAutoencoder,
)
from cospeech.metrics.genea2022 import GENEA2022_EVALUATION_JOINTS
from cospeech.metrics.histogram import hellinger_distance, speed_histograms
from cospeech.metrics.kinematic import (
    average_acceleration,
    average_jerk,
    derivative_norms,
    mean_std,
)
from cospeech.metrics.positions import (
    JOINT_SETS,
    PROTOCOLS,
    PositionSequence,
    load_folder,
    load_positions,
    motion_positions,
)

__all__ = [
    "FGD_NETWORKS",
    "GENEA2022_EVALUATION_JOINTS",
    "JOINT_SETS",
    "PROTOCOLS",
    "EvaluationReport",
    "FGDModel",
    "FGDNetwork",
    "GeneaEmbeddingNet",
    "MotionAutoencoder",
    "PositionSequence",
    "Stat",
    "audio_onsets",
    "average_acceleration",
    "average_jerk",
    "average_pairwise_distance",
    "beat_consistency",
    "derivative_norms",
    "evaluate",
    "evaluate_folders",
    "fgd_provenance",
    "file_digest",
    "frechet_distance",
    "frechet_gesture_distance",
    "hellinger_distance",
    "joint_mae",
    "l1_diversity",
    "load_folder",
    "load_positions",
    "mean_std",
    "motion_beats",
    "motion_positions",
    "motion_windows",
    "speed_histograms",
    "train_fgd_model",
]
