"""Retargeting: motion on one skeleton put on any character's BVH skeleton.

::

    from cospeech.motion import read_bvh
    from cospeech.motion.retarget import Retargeter

    motion = read_bvh("generated.bvh")
    retarget = Retargeter(motion.skeleton, "mixamo_character.bvh")
    retarget(motion).to_bvh("on_my_character.bvh")
    print(retarget.map.held)        # target joints with no source, held at rest

:mod:`~cospeech.motion.retarget.roles` (which joint is which, by naming scheme or by words),
:mod:`~cospeech.motion.retarget.mapping` (the joint map, found or read from YAML),
:mod:`~cospeech.motion.retarget.solver` (the rotations), and
:mod:`~cospeech.motion.retarget.character` (the target, read from BVH).
"""

from cospeech.motion.retarget.character import Character
from cospeech.motion.retarget.mapping import JointMap, match_joints, read_joint_map
from cospeech.motion.retarget.roles import ROLES, SCHEMES, NamingScheme, find_roles
from cospeech.motion.retarget.solver import BoneAgreement, Retargeter, RetargetStream

__all__ = [
    "ROLES",
    "SCHEMES",
    "BoneAgreement",
    "Character",
    "JointMap",
    "NamingScheme",
    "RetargetStream",
    "Retargeter",
    "find_roles",
    "match_joints",
    "read_joint_map",
]
