"""Which target joint follows which source joint: the joint map, found or read from YAML.

:func:`match_joints` pairs two skeletons through their roles (:mod:`.roles`), then pairs the
spine and neck joints between the hips, the chest and the head by their place along the chain
(a spine of four joints onto one of three: the nearest in relative length, in order). A map
file's pairs replace what was found::

    # cospeech retarget map: target joint: source joint (null: held at its rest pose)
    joints:
      mixamorig:Hips: b_root
      mixamorig:LeftHandThumb1: null

Every pair is checked against both hierarchies: a target joint's nearest paired ancestor must
follow one of its source joint's ancestors, and no source joint drives two target joints.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
import yaml

from cospeech.errors import JointMapError, RetargetError
from cospeech.motion.retarget.roles import ROLES, SIDES, _key, find_roles
from cospeech.motion.skeleton import Skeleton

__all__ = ["JointMap", "JointMapFile", "match_joints", "read_joint_map", "rest_positions"]


@dataclass(frozen=True)
class JointMap:
    """Target joint -> source joint, with what was left out.

    Args:
        pairs: Target joint name -> source joint name, in the target's joint order.
        held: Target joint name -> why it is held at its rest pose (no source).
        dropped: Source joints that no target joint follows, in the source's order.
        schemes: The naming schemes found, ``(source, target)`` (``"auto"``: by words).
        how: Target joint name -> how its pair was found (``"role left_forearm"``, ``"spine
            chain"``, ``"same name"``, ``"map file"``).
        joints: Every target joint, in its skeleton's order.
    """

    pairs: dict[str, str]
    held: dict[str, str]
    dropped: tuple[str, ...]
    schemes: tuple[str, str]
    how: dict[str, str]
    joints: tuple[str, ...]

    def to_yaml(self, source: str = "source", target: str = "target") -> str:
        """The map as a YAML map file (every target joint, ``null`` for the held ones)."""
        lines = [
            "# cospeech retarget map: target joint: source joint (null: held at its rest pose)",
            f"# source: {source} (names: {self.schemes[0]}); target: {target} "
            f"(names: {self.schemes[1]})",
        ]
        ordered = {name: self.pairs.get(name) for name in self.joints}
        body = yaml.safe_dump({"joints": ordered}, sort_keys=False, allow_unicode=True, width=1000)
        return "\n".join(lines) + "\n" + str(body)


def rest_positions(skeleton: Skeleton) -> np.ndarray:
    """``(J, 3)`` joint positions of the rest pose (every rotation zero, offsets as they are)."""
    positions = np.zeros((skeleton.n_joints, 3))
    for j, p in enumerate(skeleton.parents.tolist()):
        positions[j] = skeleton.offsets[j] + (positions[p] if p >= 0 else 0.0)
    return positions


def match_joints(
    source: Skeleton,
    target: Skeleton,
    overrides: Mapping[str, str | None] | None = None,
    target_rest: np.ndarray | None = None,
) -> JointMap:
    """Pairs the joints of ``target`` with those of ``source`` they follow.

    Args:
        source: The skeleton the motion is on.
        target: The character's skeleton.
        overrides: Target joint -> source joint (None: held), replacing what was found
            (:func:`read_joint_map` reads them from a file, checked).
        target_rest: ``(J, 3)`` rest joint positions of the target, when its rest pose is not
            its zero pose (for the chains' lengths).

    Raises:
        RetargetError: No joint in common, a source joint driving two target joints, or a
            pair whose hierarchy contradicts another's.
    """
    src, tgt = find_roles(source), find_roles(target)
    pairs: dict[int, int] = {}
    how: dict[int, str] = {}
    for role in ROLES:
        if role != "neck" and role in src.roles and role in tgt.roles:
            pairs[tgt.roles[role]] = src.roles[role]
            how[tgt.roles[role]] = f"role {role}"
    s_rest, t_rest = rest_positions(source), rest_positions(target)
    if target_rest is not None:
        t_rest = target_rest
    s_chest, t_chest = _chest(source, src.roles), _chest(target, tgt.roles)
    s_hips, t_hips = src.roles.get("hips"), tgt.roles.get("hips")
    if (
        s_chest is not None
        and t_chest is not None
        and t_chest not in pairs
        and s_chest not in pairs.values()
        and s_chest != s_hips
        and t_chest != t_hips
    ):
        pairs[t_chest], how[t_chest] = s_chest, "role chest"
    s_head, t_head = src.roles.get("head"), tgt.roles.get("head")
    chains = [
        ("spine chain", (s_hips, s_chest), (t_hips, t_chest)),
        ("neck chain", (s_chest, s_head), (t_chest, t_head)),
    ]
    for label, (s_top, s_end), (t_top, t_end) in chains:
        if s_top is None or s_end is None or t_top is None or t_end is None:
            continue
        s_chain, t_chain = _between(source, s_top, s_end), _between(target, t_top, t_end)
        s_places = _fractions(s_chain, s_rest, s_top, s_end)
        t_places = _fractions(t_chain, t_rest, t_top, t_end)
        for t, s in _pair_chains(t_chain, t_places, s_chain, s_places):
            if t not in pairs and s not in pairs.values():
                pairs[t], how[t] = s, label
    if "neck" in src.roles and "neck" in tgt.roles:  # a neck outside a chain (no head, chest)
        t, s = tgt.roles["neck"], src.roles["neck"]
        if t not in pairs and s not in pairs.values():
            pairs[t], how[t] = s, "role neck"
    # Joints of the same name (a twist joint of both, the whole skeleton when it is the same).
    s_keys = {_key(n): j for j, n in enumerate(source.names)}
    for t, name in enumerate(target.names):
        same = s_keys.get(_key(name))
        if t not in pairs and same is not None and same not in pairs.values():
            pairs[t], how[t] = same, "same name"
    named = {target.names[t]: source.names[s] for t, s in pairs.items()}
    found = {target.names[t]: how[t] for t in pairs}
    for name, given in (overrides or {}).items():
        if name not in target.names:
            raise RetargetError(_unknown("target joint", name, target, "the character"))
        if given is not None and given not in source.names:
            raise RetargetError(_unknown("source joint", given, source, "the source skeleton"))
        named.pop(name, None)
        found.pop(name, None)
        for other in [t for t, s in named.items() if s == given and found[t] != "map file"]:
            del named[other], found[other]  # the file's pair wins over one found
        if given is not None:
            named[name], found[name] = given, "map file"
    return _checked(source, target, named, found, (src.scheme, tgt.scheme), overrides or {})


def _chest(skeleton: Skeleton, roles: dict[str, int]) -> int | None:
    """Where the arms and the neck branch: the nearest common ancestor of them (or None)."""
    ends = [roles.get(f"{side}_shoulder", roles.get(f"{side}_arm")) for side in SIDES] + [
        roles.get("neck", roles.get("head"))
    ]
    found = [j for j in ends if j is not None]
    if len(found) < 2:
        return None
    parents = skeleton.parents.tolist()
    lines = []
    for j in found:
        line = []
        j = parents[j]
        while j >= 0:
            line.append(j)
            j = parents[j]
        lines.append(line)
    common = set(lines[0]).intersection(*lines[1:])
    return next((j for j in lines[0] if j in common), None)


def _between(skeleton: Skeleton, top: int, bottom: int) -> list[int]:
    """Joints strictly between ``top`` and its descendant ``bottom``, top first (or none)."""
    parents = skeleton.parents.tolist()
    line = []
    j = parents[bottom]
    while j >= 0 and j != top:
        line.append(j)
        j = parents[j]
    return line[::-1] if j == top else []


def _fractions(chain: list[int], rest: np.ndarray, top: int, bottom: int) -> list[float]:
    """Each chain joint's place along ``top -> bottom``, 0 to 1, by rest length."""
    points = [top, *chain, bottom]
    steps = np.linalg.norm(np.diff(rest[points], axis=0), axis=1)
    total = float(steps.sum())
    cumulative = np.cumsum(steps)[:-1]
    if total <= 0:
        return [(k + 1) / (len(chain) + 1) for k in range(len(chain))]
    return [float(c) / total for c in cumulative]


def _pair_chains(
    t_chain: list[int], ft: list[float], s_chain: list[int], fs: list[float]
) -> list[tuple[int, int]]:
    """Order-keeping pairs of two chains' joints, nearest in place (``ft``, ``fs``: 0 to 1).

    As many pairs as the shorter chain has joints, with the least total difference in place.
    """
    swap = len(ft) > len(fs)
    a, b = (fs, ft) if swap else (ft, fs)  # every element of a is paired
    n, m = len(a), len(b)
    if n == 0:
        return []
    inf = float("inf")
    cost = np.full((n + 1, m + 1), inf)
    cost[0, :] = 0.0
    for i in range(1, n + 1):
        for j in range(i, m + 1):
            cost[i, j] = min(cost[i, j - 1], cost[i - 1, j - 1] + abs(a[i - 1] - b[j - 1]))
    picked, i, j = [], n, m
    while i > 0:
        if j > i and cost[i, j] == cost[i, j - 1]:
            j -= 1
            continue
        picked.append((i - 1, j - 1))
        i, j = i - 1, j - 1
    out = []
    for ia, jb in picked[::-1]:
        t, s = (t_chain[jb], s_chain[ia]) if swap else (t_chain[ia], s_chain[jb])
        out.append((t, s))
    return out


def _checked(
    source: Skeleton,
    target: Skeleton,
    named: dict[str, str],
    how: dict[str, str],
    schemes: tuple[str, str],
    overrides: Mapping[str, str | None],
) -> JointMap:
    """The pairs in the target's order, checked against both hierarchies, with the report."""
    if not named:
        raise RetargetError(
            f"no joint of the character ({target.n_joints} joints, e.g. "
            f"{', '.join(target.names[:4])}) matches one of the source's ({source.n_joints}, e.g. "
            f"{', '.join(source.names[:4])}); give a map file (--map) pairing them"
        )
    t_index = {n: j for j, n in enumerate(target.names)}
    s_parents = source.parents.tolist()
    held: dict[str, str] = {}
    pairs: dict[str, str] = {}
    driven: dict[str, str] = {}
    lines: dict[str, int] = getattr(overrides, "lines", {})

    def refuse(message: str, name: str) -> JointMapError | RetargetError:
        if name in lines:  # the map file's pair: its line
            return JointMapError(message, getattr(overrides, "path", None), lines[name])
        return RetargetError(message)

    for name in sorted(named, key=t_index.__getitem__):
        s_name = named[name]
        if s_name in driven:
            raise refuse(
                f"source joint {s_name!r} is given to two target joints, {driven[s_name]!r} and "
                f"{name!r}; a source joint drives one",
                name if name in lines else driven[s_name],
            )
        if len(target.rotation_order(t_index[name])) < 3:
            held[name] = f"{len(target.rotation_order(t_index[name]))} rotation channels, not 3"
            continue
        driven[s_name] = name
        pairs[name] = s_name
    # A paired joint's nearest paired ancestor must follow an ancestor of its source joint:
    # from a map file that is the user's error; from names, the pair is not kept.
    t_parents = target.parents.tolist()
    s_index = {n: j for j, n in enumerate(source.names)}
    for name in list(pairs):
        s_name = pairs[name]
        p = t_parents[t_index[name]]
        while p >= 0 and target.names[p] not in pairs:
            p = t_parents[p]
        if p < 0:
            continue
        above, j = s_index[pairs[target.names[p]]], s_parents[s_index[s_name]]
        while j >= 0 and j != above:
            j = s_parents[j]
        if j >= 0:
            continue
        upper = target.names[p]
        problem = (
            f"{s_name!r}, which is not below {pairs[upper]!r}, the source of its paired "
            f"ancestor {upper!r}"
        )
        if how.get(name) == "map file":
            raise refuse(f"target joint {name!r} follows {problem}", name)
        if how.get(upper) == "map file":  # the file's pair leaves the ones found below it out
            raise refuse(
                f"{upper}: {pairs[upper]} leaves {name!r} (found: {s_name!r}) without a source "
                f"below {pairs[upper]!r}; pair or hold the joints below {upper!r} in the map too",
                upper,
            )
        del pairs[name]
        held[name] = f"its source {problem}"
    for name in target.names:
        if name not in pairs and name not in held:
            held[name] = "no source joint" + (" (map file)" if name in overrides else "")
    kept = set(pairs.values())
    dropped = tuple(n for n in source.names if n not in kept)
    held = {n: held[n] for n in target.names if n in held}
    return JointMap(pairs, held, dropped, schemes, {n: how[n] for n in pairs}, target.names)


class JointMapFile(dict[str, "str | None"]):
    """A map file's pairs (target joint -> source joint or None), with the line of each."""

    def __init__(self) -> None:
        super().__init__()
        self.path: str | None = None
        self.lines: dict[str, int] = {}


def read_joint_map(
    path: str | PathLike[str],
    source: Skeleton,
    target: Skeleton,
    target_name: str = "the character",
) -> JointMapFile:
    """A map file's pairs (target joint -> source joint or None), each name checked.

    Returns:
        The pairs, with the line of each (:class:`JointMapFile`), so that a pair found to
        contradict the hierarchies later is named by its line too.

    Raises:
        JointMapError: Naming the file and line: not YAML, no ``joints`` mapping, or a name
            neither skeleton has (with the nearest names it does have).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise JointMapError(
            f"cannot read the map: {getattr(exc, 'strerror', None) or exc}", path
        ) from exc
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = None if mark is None else mark.line + 1
        raise JointMapError(f"not YAML: {getattr(exc, 'problem', exc)}", path, line) from None
    expected = "expected a mapping 'joints:' of target joint: source joint (or null)"
    if not isinstance(root, yaml.MappingNode):
        raise JointMapError(expected, path, 1 if root is None else root.start_mark.line + 1)
    joints = None
    for key, value in root.value:
        if key.value != "joints":
            raise JointMapError(
                f"unknown key {key.value!r}; {expected}", path, key.start_mark.line + 1
            )
        joints = value
    if not isinstance(joints, yaml.MappingNode):
        raise JointMapError(expected, path, 1 if joints is None else joints.start_mark.line + 1)
    out = JointMapFile()
    out.path = str(path)
    for key, value in joints.value:
        line = key.start_mark.line + 1
        if not isinstance(key, yaml.ScalarNode) or not isinstance(value, yaml.ScalarNode):
            raise JointMapError(f"{expected}, each on one line", path, line)
        t_name = key.value
        s_name = None if value.tag == "tag:yaml.org,2002:null" else value.value
        if t_name not in target.names:
            raise JointMapError(_unknown("target joint", t_name, target, target_name), path, line)
        if s_name is not None and s_name not in source.names:
            raise JointMapError(
                _unknown("source joint", s_name, source, "the source skeleton"),
                path,
                value.start_mark.line + 1,
            )
        if t_name in out:
            raise JointMapError(f"target joint {t_name!r} is given twice", path, line)
        out[t_name] = s_name
        out.lines[t_name] = line
    return out


def _unknown(what: str, name: str, skeleton: Skeleton, where: str) -> str:
    tail = [n for n in skeleton.names if n.lower().endswith(name.lower())]  # a prefix left out
    near = tail[:3] or difflib.get_close_matches(name, skeleton.names, n=3)
    hint = (
        f"; nearest: {', '.join(near)}"
        if near
        else f" (it has {', '.join(skeleton.names[:4])}, ...)"
    )
    return f"{what} {name!r} is not in {where}{hint}"
