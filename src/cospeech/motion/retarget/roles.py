"""Joint roles: which joint of a skeleton is its hips, its left forearm, its right index finger.

Two skeletons are paired through roles. A skeleton of a known naming scheme gets them from the
scheme's table (:data:`SCHEMES`: GENEA/Talking-With-Hands, SMPL-X, Mixamo, 3ds Max Biped, plain
``Hips/Spine/LeftArm`` names); any other from its names' words and its hierarchy
(:func:`auto_roles`). The spine and neck joints are not roles: they are the chains between the
hips, the chest (where the arms branch) and the head, paired by their place along the chain
(:mod:`cospeech.motion.retarget.mapping`).
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Callable
from dataclasses import dataclass

from cospeech.motion.skeleton import Skeleton

__all__ = [
    "CENTRE_ROLES",
    "FINGERS",
    "LIMB_PARTS",
    "ROLES",
    "SCHEMES",
    "SIDES",
    "NamingScheme",
    "SkeletonRoles",
    "auto_roles",
    "find_roles",
]

SIDES = ("left", "right")
#: A side's limb joints, from the collarbone and the hip down.
LIMB_PARTS = ("shoulder", "arm", "forearm", "hand", "upleg", "leg", "foot", "toe")
FINGERS = ("thumb", "index", "middle", "ring", "pinky")
#: Finger segments: 0 is a metacarpal (GENEA's), 1 the proximal, 3 the distal.
SEGMENTS = (0, 1, 2, 3)
CENTRE_ROLES = ("hips", "neck", "head")

#: Every role, in the order maps and reports list them.
ROLES: tuple[str, ...] = (
    *CENTRE_ROLES,
    *(f"{side}_{part}" for side in SIDES for part in LIMB_PARTS),
    *(f"{side}_{finger}{k}" for side in SIDES for finger in FINGERS for k in SEGMENTS),
)


def _key(name: str) -> str:
    """A name for comparing: lower case, without spaces, underscores, hyphens and dots."""
    return re.sub(r"[\s_\-.]", "", name).lower()


@dataclass(frozen=True)
class NamingScheme:
    """A family of skeletons whose joints are named alike.

    Args:
        name: Its name in reports and map files.
        roles: Role -> joint names it may have (the first present wins), compared without
            case, spaces, underscores or hyphens.
        prefix: A regular expression for a prefix its names may carry (``mixamorig:``,
            ``Bip01``), matched on the compared form.
    """

    name: str
    roles: dict[str, tuple[str, ...]]
    prefix: str = ""

    def match(self, skeleton: Skeleton) -> dict[str, int]:
        """Role -> joint index, for each role whose joint the skeleton has."""
        keys: dict[str, int] = {}
        for j, name in enumerate(skeleton.names):
            key = _key(name)
            if self.prefix:
                key = re.sub(f"^(?:{self.prefix})", "", key)
            keys.setdefault(key, j)
        found = {}
        for role, names in self.roles.items():
            for name in names:
                if _key(name) in keys:
                    found[role] = keys[_key(name)]
                    break
        return found


def _genea() -> dict[str, tuple[str, ...]]:
    roles: dict[str, tuple[str, ...]] = {
        "hips": ("b_root",),
        "neck": ("b_neck0",),
        "head": ("b_head",),
    }
    parts = dict(zip(LIMB_PARTS, ("shoulder", "arm", "forearm", "wrist"), strict=False))
    parts |= {"upleg": "upleg", "leg": "leg", "foot": "foot", "toe": "toe"}
    for side in SIDES:
        s = side[0]
        roles |= {f"{side}_{part}": (f"b_{s}_{n}",) for part, n in parts.items()}
        roles |= {f"{side}_{f}{k}": (f"b_{s}_{f}{k}",) for f in FINGERS for k in SEGMENTS}
    return roles


def _smplx() -> dict[str, tuple[str, ...]]:
    roles: dict[str, tuple[str, ...]] = {"hips": ("pelvis",), "neck": ("neck",), "head": ("head",)}
    names = ("collar", "shoulder", "elbow", "wrist", "hip", "knee", "ankle", "foot")
    for side in SIDES:
        roles |= {f"{side}_{p}": (f"{side}_{n}",) for p, n in zip(LIMB_PARTS, names, strict=True)}
        roles |= {f"{side}_{f}{k}": (f"{side}_{f}{k}",) for f in FINGERS for k in (1, 2, 3)}
    return roles


def _plain() -> dict[str, tuple[str, ...]]:
    roles: dict[str, tuple[str, ...]] = {"hips": ("Hips",), "neck": ("Neck",), "head": ("Head",)}
    for side in SIDES:
        s = side.capitalize()
        roles |= {
            f"{side}_shoulder": (f"{s}Shoulder",),
            f"{side}_arm": (f"{s}Arm",),
            f"{side}_forearm": (f"{s}ForeArm",),
            f"{side}_hand": (f"{s}Hand",),
            f"{side}_upleg": (f"{s}UpLeg",),
            f"{side}_leg": (f"{s}Leg",),
            f"{side}_foot": (f"{s}Foot",),
            f"{side}_toe": (f"{s}ToeBase", f"{s}Toe", f"{s}Toes"),
        }
        roles |= {
            f"{side}_{f}{k}": (f"{s}Hand{f.capitalize()}{k}", f"{s}{f.capitalize()}{k}")
            for f in FINGERS
            for k in (1, 2, 3)
        }
    return roles


def _biped() -> dict[str, tuple[str, ...]]:
    roles: dict[str, tuple[str, ...]] = {"hips": ("Pelvis",), "neck": ("Neck",), "head": ("Head",)}
    parts = ("Clavicle", "UpperArm", "Forearm", "Hand", "Thigh", "Calf", "Foot", "Toe0")
    for side in SIDES:
        s = side[0].upper()
        roles |= {f"{side}_{p}": (f"{s} {n}",) for p, n in zip(LIMB_PARTS, parts, strict=True)}
        # Biped's FingerN is a finger's first joint, FingerN1 and FingerN2 the next; 0 the thumb.
        for n, finger in enumerate(FINGERS):
            roles |= {
                f"{side}_{finger}{k}": (f"{s} Finger{n}{'' if k == 1 else k - 1}",)
                for k in (1, 2, 3)
            }
    return roles


#: The naming schemes known by name, in the order they are tried.
SCHEMES: dict[str, NamingScheme] = {
    "genea": NamingScheme("genea", _genea()),
    "smplx": NamingScheme("smplx", _smplx()),
    "mixamo": NamingScheme("mixamo", _plain(), prefix=r"mixamorig\d*:"),
    "biped": NamingScheme("biped", _biped(), prefix=r"bip0*1"),
    "plain": NamingScheme("plain", _plain()),
}
# A scheme is a skeleton's when it names this many of its joints, the hips among them.
_SCHEME_MIN = 6


@dataclass(frozen=True)
class SkeletonRoles:
    """The roles found on one skeleton.

    Args:
        roles: Role -> joint index.
        scheme: The naming scheme they came from, or ``"auto"`` (names' words and hierarchy).
    """

    roles: dict[str, int]
    scheme: str


def find_roles(skeleton: Skeleton) -> SkeletonRoles:
    """The roles of ``skeleton``'s joints: by the best-fitting scheme, else by their words.

    A scheme is taken when it names at least as many roles as the words do.
    """
    best: tuple[int, str, dict[str, int]] | None = None
    for scheme in SCHEMES.values():
        found = scheme.match(skeleton)
        enough = "hips" in found and len(found) >= _SCHEME_MIN
        if enough and (best is None or len(found) > best[0]):
            best = (len(found), scheme.name, found)
    auto = _consistent(skeleton, auto_roles(skeleton))
    if best is not None:
        if best[1] == "mixamo" and not any(":" in n for n in skeleton.names):
            best = (best[0], "plain", best[2])
        found = _consistent(skeleton, best[2])
        # A scheme's names on another family's skeleton (Biovision's LeftShoulder is not
        # Mixamo's) name fewer of its body's joints than their words do.
        if _body(found) >= _body(auto):
            return SkeletonRoles(found, best[1])
    return SkeletonRoles(auto, "auto")


def _body(roles: dict[str, int]) -> int:
    return sum(1 for role in roles if not any(f in role for f in FINGERS))


# -- automatic: the words of the names, then the hierarchy ---------------------------------------

# Joints that are not a body part of their own: helpers, twist bones, tips.
_HELPER = {"twist", "roll", "helper", "nub", "end", "null", "tip", "dummy", "share", "adj", "top"}
_WORDS: tuple[tuple[str, Callable[[list[str]], bool]], ...] = (
    (
        "finger",
        lambda w: (
            bool({"thumb", "index", "middle", "ring", "pinky", "pinkie", "little"} & set(w))
            or any(x.startswith("finger") for x in w)
        ),
    ),
    ("toe", lambda w: bool({"toe", "toes", "toebase", "ball"} & set(w))),
    ("foot", lambda w: bool({"foot", "ankle"} & set(w))),
    (
        "upleg",
        lambda w: (
            bool({"thigh", "upleg", "upperleg"} & set(w))
            or _pair(w, ("up", "upper"), "leg")
            or ("hip" in w and _sided(w))
        ),
    ),
    ("leg", lambda w: bool({"shin", "calf", "knee", "lowerleg", "leg"} & set(w))),
    ("hand", lambda w: bool({"hand", "wrist"} & set(w))),
    (
        "forearm",
        lambda w: (
            bool({"forearm", "lowerarm", "elbow"} & set(w)) or _pair(w, ("fore", "lower"), "arm")
        ),
    ),
    ("shoulder", lambda w: bool({"clavicle", "collar"} & set(w))),
    ("shoulder?", lambda w: "shoulder" in w),
    (
        "arm",
        lambda w: (
            bool({"arm", "upperarm", "shldr", "humerus"} & set(w))
            or _pair(w, ("up", "upper"), "arm")
        ),
    ),
    ("head", lambda w: "head" in w),
    ("neck", lambda w: "neck" in w),
    ("hips", lambda w: bool({"hips", "hip", "pelvis"} & set(w))),
)


def _pair(words: list[str], first: tuple[str, ...], second: str) -> bool:
    return any(a in first and b == second for a, b in itertools.pairwise(words))


def _sided(words: list[str]) -> bool:
    return _side(words) is not None


# Words a part is named by, for splitting a side letter off all-lower-case names ("lshoulder").
_VOCABULARY = {
    "thumb", "index", "middle", "ring", "pinky", "toe", "toes", "foot", "ankle", "thigh", "upleg",
    "hip", "shin", "calf", "knee", "leg", "hand", "wrist", "forearm", "elbow", "clavicle",
    "collar", "shoulder", "shldr", "arm", "upperarm", "lowerarm", "upperleg", "lowerleg",
    "toebase", "head", "neck", "hips", "spine", "pinkie", "little", "up",
    "fore", "base",
}  # fmt: skip
_SIDE_WORDS = {"left", "right"}


def _words(name: str) -> list[str]:
    """``"mixamorig:LeftHandIndex1"`` -> ``["left", "hand", "index", "1"]``, ``"lknee"`` too."""
    name = name.rsplit(":", 1)[-1]
    spaced = re.sub(r"([a-z])([A-Z])", r"\1 \2", name)
    spaced = re.sub(r"([A-Za-z])(\d)", r"\1 \2", spaced)
    words = []
    for w in re.split(r"[\s_\-.]+", spaced.lower()):
        if w[:1] in ("l", "r") and w[1:] in _VOCABULARY:
            words += [w[0], w[1:]]
        elif w:
            words += _glued(w) or [w]
    return words


def _glued(word: str) -> list[str] | None:
    """``"lefthandindex"`` -> ``["left", "hand", "index"]``: a run of known words, else None."""
    if word in _VOCABULARY or word in _SIDE_WORDS:
        return [word]
    for k in range(len(word) - 1, 0, -1):  # the longest known first word
        head = word[:k]
        if head in _VOCABULARY or head in _SIDE_WORDS:
            rest = _glued(word[k:])
            if rest is not None:
                return [head, *rest]
    return None


def _side(words: list[str]) -> str | None:
    for w in words:
        if w in ("l", "left"):
            return "left"
        if w in ("r", "right"):
            return "right"
    return None


def auto_roles(skeleton: Skeleton) -> dict[str, int]:
    """Roles from the words of the joints' names, checked against the hierarchy.

    A joint's words give its part (``LeftForeArm``, ``lShin``, ``Bip01 R Calf``, ``hand_l``) and
    side; helpers (twist, roll, end, tip joints) get none. Where several joints have the same
    role, the one nearest the root takes it. A joint called ``shoulder`` is the collarbone when
    the side has an ``arm`` joint and no ``clavicle`` or ``collar``, else the upper arm
    (SMPL-X's and Biovision's spelling). Fingers are numbered down their chain.
    """
    found: dict[str, list[int]] = {}
    fingers: dict[tuple[str, str], list[int]] = {}
    numbers = [_finger_number(_words(n)) for n in skeleton.names]
    first = 1 if 0 not in numbers and 5 in numbers else 0
    for j, name in enumerate(skeleton.names):
        words = _words(name)
        if _HELPER & set(words):
            continue
        part = next((p for p, test in _WORDS if test(words)), None)
        if part is None:
            continue
        side = _side(words)
        if part in CENTRE_ROLES:
            if side is None:
                found.setdefault(part, []).append(j)
            continue
        if side is None:
            continue
        if part == "finger":
            finger = _finger(words, first)
            if finger is not None:
                fingers.setdefault((side, finger), []).append(j)
            continue
        found.setdefault(f"{side}_{part}", []).append(j)
    depth = _depths(skeleton)
    for side in SIDES:  # "shoulder": a collarbone above an upper arm, else the upper arm
        unsure = found.pop(f"{side}_shoulder?", [])
        if unsure:
            part = (
                "arm" if f"{side}_shoulder" in found or f"{side}_arm" not in found else "shoulder"
            )
            found.setdefault(f"{side}_{part}", unsure)
    roles = {role: min(js, key=lambda j: depth[j]) for role, js in found.items()}
    if "hips" not in roles and "left_upleg" in roles and "right_upleg" in roles:
        hips = _common_ancestor(skeleton, roles["left_upleg"], roles["right_upleg"])
        if hips >= 0:
            roles["hips"] = hips
    for (side, finger), joints in fingers.items():
        chain = sorted(joints, key=lambda j: depth[j])
        # Numbered down the chain from its names' last number (GENEA's index0 is a metacarpal,
        # Mixamo's Index4 and Unreal's index_04 a tip), else from 1.
        numbers = [_last_number(_words(skeleton.names[j])) for j in chain]
        first = numbers[0] if numbers[0] is not None and numbers[0] in SEGMENTS else 1
        for k, j in enumerate(chain):
            if first + k in SEGMENTS:
                roles[f"{side}_{finger}{first + k}"] = j
    return roles


def _last_number(words: list[str]) -> int | None:
    numbers = [w for w in words if w.isdigit()]
    return int(numbers[-1]) if numbers else None


def _finger(words: list[str], first: int) -> str | None:
    """The finger a joint's words name; ``first``: the thumb's N in ``fingerN`` (Biped 0)."""
    for w in words:
        if w in FINGERS:
            return w
        if w in ("pinkie", "little"):
            return "pinky"
    n = _finger_number(words)
    return None if n is None or not 0 <= n - first < 5 else FINGERS[n - first]


def _finger_number(words: list[str]) -> int | None:
    for w, nxt in zip(words, [*words[1:], ""], strict=True):
        if w == "finger" and nxt[:1].isdigit():
            return int(nxt[0])
    return None


def _common_ancestor(skeleton: Skeleton, a: int, b: int) -> int:
    parents = skeleton.parents.tolist()
    line = set()
    while a >= 0:
        line.add(a)
        a = parents[a]
    while b >= 0 and b not in line:
        b = parents[b]
    return b


def _depths(skeleton: Skeleton) -> list[int]:
    depth: list[int] = []
    for p in skeleton.parents.tolist():
        depth.append(0 if p < 0 else depth[p] + 1)
    return depth


# A limb's roles, each below the one before it.
_LIMB_ORDER = (("shoulder", "arm", "forearm", "hand"), ("upleg", "leg", "foot", "toe"))


def _consistent(skeleton: Skeleton, roles: dict[str, int]) -> dict[str, int]:
    """Drops roles against the hierarchy.

    A forearm not below its arm, a finger not below its hand, a limb not below the hips.
    """
    parents = skeleton.parents.tolist()

    def below(j: int, ancestor: int) -> bool:
        while j >= 0:
            j = parents[j]
            if j == ancestor:
                return True
        return False

    kept = dict(roles)
    hips = kept.get("hips")
    for side in SIDES:
        for limb in _LIMB_ORDER:
            above = hips
            for part in limb:
                role = f"{side}_{part}"
                if role not in kept:
                    continue
                if above is not None and not below(kept[role], above):
                    del kept[role]
                    continue
                above = kept[role]
        hand = kept.get(f"{side}_hand")
        for finger in FINGERS:
            above = hand
            for k in SEGMENTS:
                role = f"{side}_{finger}{k}"
                if role in kept:
                    if above is None or not below(kept[role], above):
                        del kept[role]
                        continue
                    above = kept[role]
    for role in ("neck", "head"):
        if role in kept and hips is not None and not below(kept[role], hips):
            del kept[role]
    return kept
