"""``Retargeter``: motion on one skeleton -> motion on a character's skeleton.

Each paired target joint turns, in world space, as its source joint turns from its rest pose,
after a fixed rest alignment that takes the target's rest bones onto the source's (a T-pose
character driven by an A-pose source, or the reverse, starts from the same pose). Then the
joint's bone to its next paired joint is turned onto the direction the source's bone has in
that frame, so that joints the target lacks (a fourth spine joint, twist joints) or has more of
do not bend its bones away from the source's; the turn about the bone itself comes from the
source joint. Unpaired target joints hold their rest pose relative to their parent.

The two skeletons may use other axes (Z up, facing -Z): both rest poses give an up direction
(hips to head) and a left-right one (right to left limbs), and the source's world is turned onto
the target's. The target's topmost paired joint (its hips) is placed where the source's is,
scaled by the skeletons' hip heights (or their bones' lengths, without legs), in world space:
both files' floors at their origins, whatever their root offsets say.

Everything is per frame, in batches of frames, so a stream is the same as one call
(:class:`RetargetStream`); only the Euler angles are unwrapped from frame to frame.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike

import numpy as np
from numpy.typing import NDArray

from cospeech.errors import MotionError
from cospeech.motion.kinematics import forward_kinematics, local_rotations, local_translations
from cospeech.motion.resample import resample, same_rate
from cospeech.motion.retarget.character import Character
from cospeech.motion.retarget.mapping import (
    JointMap,
    match_joints,
    read_joint_map,
    rest_positions,
)
from cospeech.motion.retarget.roles import SIDES, find_roles
from cospeech.motion.rotations import entries_to_euler, euler_to_entries
from cospeech.motion.skeleton import Motion, Skeleton

__all__ = ["BoneAgreement", "RetargetStream", "Retargeter"]

Array = NDArray[np.float64]
# Frames solved together: large enough for numpy, small enough to stay in the cache.
_BATCH = 512
_EYE = np.eye(3)


@dataclass(frozen=True)
class BoneAgreement:
    """How closely the target's bones point where the source's do, over a clip.

    A bone is a paired joint and the next paired joint down its chain (the hips' is the
    spine's, a hand's its middle or index finger's); where a joint has more paired children
    (the hips' thighs, the chest's collarbones, the other fingers) those are its branches.
    A bone follows the source's direction by construction; a branch as closely as the rest
    poses' shapes agree (a wider pelvis, a thumb set at another angle).

    Args:
        mean: Mean over frames and bones of the cosine between their world directions.
        bones: ``"upper->lower"`` (target names) -> mean cosine over the frames.
        branches_mean: The same over the branches (NaN without any).
        branches: Each branch's mean cosine.
    """

    mean: float
    bones: dict[str, float]
    branches_mean: float
    branches: dict[str, float]

    @property
    def worst(self) -> tuple[str, float]:
        """The bone whose directions agree least, and its cosine."""
        name = min(self.bones, key=self.bones.__getitem__)
        return name, self.bones[name]


class Retargeter:
    """Puts motion of one skeleton on a character.

    Args:
        source: The skeleton of the motion to retarget.
        character: The character (:meth:`Character.read`), or a BVH file of it.
        joint_map: Target joint -> source joint (None: held) replacing the pairs found, or a
            YAML map file of them (:func:`~cospeech.motion.retarget.read_joint_map`).
        fps: The frame rate of the motion returned: None for the character file's, 0 for the
            source motion's own.
        scale: Target units per source unit of the root's movement; None for the ratio of
            the skeletons' hip heights (their bones' lengths, without legs).

    Raises:
        MotionError: The source skeleton's offsets are unknown (SMPL-X without its model file).
        RetargetError: The skeletons have no joint in common, or the map contradicts them.
        JointMapError: The map file names joints neither skeleton has.
    """

    def __init__(
        self,
        source: Skeleton,
        character: Character | str | PathLike[str],
        joint_map: Mapping[str, str | None] | str | PathLike[str] | None = None,
        fps: float | None = None,
        scale: float | None = None,
    ) -> None:
        if not np.isfinite(source.offsets).all():
            raise MotionError(
                "the source skeleton's offsets are unknown (SMPL-X motion read without the model "
                "file): retargeting needs them; give the SMPL-X model file (--smplx-model, or "
                "$COSPEECH_SMPLX_MODEL)"
            )
        if not isinstance(character, Character):
            character = Character.read(character)
        if character.rest is None and character.zero_pose_is_a_line():
            warnings.warn(
                f"{character.name}: its zero pose lays every bone along one axis, not a body's "
                "pose; if a frame of the file stands it up, take that frame as its rest pose "
                "(--rest-frame 0; Character.read(path, rest_frame=0))",
                stacklevel=2,
            )
        self.source = source
        self.character = character
        target = character.skeleton
        self.target = target
        t_rest = self._rest(character)
        if joint_map is None or isinstance(joint_map, Mapping):
            overrides = joint_map
        else:
            overrides = read_joint_map(joint_map, source, target, character.name)
        self.map: JointMap = match_joints(source, target, overrides, t_rest[1])
        self.fps = character.fps if fps is None else (None if fps == 0 else float(fps))
        self._prepare(t_rest, scale)

    # -- set-up ---------------------------------------------------------------------------------
    def _rest(self, character: Character) -> tuple[Array, Array]:
        """The target's rest world rotations ``(J, 3, 3)`` and positions ``(J, 3)``."""
        skeleton = character.skeleton
        if character.rest is None:
            return np.tile(_EYE, (skeleton.n_joints, 1, 1)), rest_positions(skeleton)
        rest = Motion(skeleton, character.rest[None], 1.0 / character.fps)
        positions, rotations = forward_kinematics(
            skeleton.parents, local_rotations(rest), local_translations(rest)
        )
        return rotations[0], positions[0]

    def _prepare(self, t_rest: tuple[Array, Array], scale: float | None) -> None:
        source, target = self.source, self.target
        s_index = {n: j for j, n in enumerate(source.names)}
        t_index = {n: j for j, n in enumerate(target.names)}
        t_joints = [t_index[n] for n in self.map.pairs]  # target order
        s_joints = [s_index[s] for s in self.map.pairs.values()]
        slot = {t: m for m, t in enumerate(t_joints)}
        n_slots = len(t_joints)
        t_rot, t_pos = t_rest
        s_pos = rest_positions(source)
        self.axes = _axes(source, s_pos, target, t_pos)  # target world -> source world
        t_parents = target.parents.tolist()

        def paired_above(j: int) -> int:  # slot of the nearest paired strict ancestor, or -1
            j = t_parents[j]
            while j >= 0 and j not in slot:
                j = t_parents[j]
            return slot.get(j, -1)

        above = [paired_above(t) for t in t_joints]
        # Owner of every target joint: 1 + the slot whose turn it carries, 0 for none.
        owner = np.zeros(target.n_joints, dtype=np.int64)
        for j in range(target.n_joints):
            owner[j] = (
                1 + slot[j] if j in slot else (owner[t_parents[j]] if t_parents[j] >= 0 else 0)
            )
        # Links: bones between a paired joint and its nearest paired ancestor.
        size = float(np.ptp(s_pos, axis=0).max()) or 1.0
        t_size = float(np.ptp(t_pos, axis=0).max()) or 1.0
        links: list[tuple[int, int, Array, Array]] = []  # (upper slot, lower slot, u, v)
        for m, a in enumerate(above):
            if a < 0:
                continue
            u = self.axes @ (t_pos[t_joints[m]] - t_pos[t_joints[a]])
            v = s_pos[s_joints[m]] - s_pos[s_joints[a]]
            if np.linalg.norm(u) > 1e-6 * t_size and np.linalg.norm(v) > 1e-6 * size:
                links.append((a, m, u, v))
        self._links = links
        descendants = np.zeros(n_slots, dtype=np.int64)
        for m in range(n_slots - 1, -1, -1):
            if above[m] >= 0:
                descendants[above[m]] += 1 + descendants[m]
        incoming = {m: u for _, m, u, _ in links}
        align = np.tile(_EYE, (n_slots, 1, 1))
        primary: list[tuple[int, int, Array]] = []
        for m in range(n_slots):
            mine = [(lo, u, v) for a, lo, u, v in links if a == m]
            if not mine:
                align[m] = align[above[m]] if above[m] >= 0 else _EYE
                continue
            if m in incoming:  # the bone that carries on the way in
                d = incoming[m] / np.linalg.norm(incoming[m])
                best = max(mine, key=lambda x: float(x[1] @ d) / np.linalg.norm(x[1]))
            else:
                best = max(mine, key=lambda x: descendants[x[0]])
            align[m] = _rest_alignment(best, [x for x in mine if x is not best])
            primary.append((m, best[0], best[1] / np.linalg.norm(best[1])))
        self._align = np.moveaxis(align, 0, -1)  # (3, 3, M)
        # (slot, its chain child's source joint, the bone's target rest direction, child slot)
        self._primary = (
            np.asarray([p[0] for p in primary], dtype=np.int64),
            np.asarray([s_joints[p[1]] for p in primary], dtype=np.int64),
            np.asarray([p[2] for p in primary]).reshape(-1, 3).T,
            np.asarray([p[1] for p in primary], dtype=np.int64),
        )
        self._slots_t = np.asarray(t_joints, dtype=np.int64)
        self._slots_s = np.asarray(s_joints, dtype=np.int64)
        self._parent_owner = np.asarray(
            [owner[t_parents[t]] if t_parents[t] >= 0 else 0 for t in t_joints], dtype=np.int64
        )
        self._zero_rest = self.character.rest is None
        parent_rest = [t_rot[t_parents[t]] if t_parents[t] >= 0 else _EYE for t in t_joints]
        self._rest_parent = np.moveaxis(np.asarray(parent_rest).reshape(-1, 3, 3), 0, -1)
        self._rest_own = np.moveaxis(t_rot[t_joints].reshape(-1, 3, 3), 0, -1)
        self._source_fk = _SourceKinematics(source, self._needed(s_joints))
        at = self._source_fk.where
        self._fk_slots = np.asarray([at[j] for j in s_joints], dtype=np.int64)
        # The vectors a frame needs: each chain bone's, and the anchor's position (the last).
        spans: list[tuple[int | None, int]] = [
            (s_joints[int(m)], int(j))
            for m, j in zip(self._primary[0], self._primary[1], strict=True)
        ]
        self._source_fk.prepare_spans([*spans, (None, s_joints[0])])
        self._turn_axes = not np.array_equal(self.axes, _EYE)
        # Euler groups of the paired target joints.
        groups: dict[str, tuple[list[int], list[list[int]]]] = {}
        for m, t in enumerate(t_joints):
            group = groups.setdefault(target.rotation_order(t), ([], []))
            group[0].append(m)
            group[1].append(target.rotation_columns(t))
        self._euler = [(o, np.asarray(ms), np.asarray(cs)) for o, (ms, cs) in groups.items()]
        self._rotation_columns = np.concatenate([c.reshape(-1) for _, _, c in self._euler])
        self._rest_channels = self.character.rest_channels()
        self._root_motion(t_joints, s_joints, s_pos, t_pos, t_rot, scale)

    def _needed(self, s_joints: list[int]) -> list[int]:
        parents = self.source.parents.tolist()
        needed: set[int] = set()
        for j in s_joints:
            while j >= 0 and j not in needed:
                needed.add(j)
                j = parents[j]
        return sorted(needed)

    def _root_motion(
        self,
        t_joints: list[int],
        s_joints: list[int],
        s_pos: Array,
        t_pos: Array,
        t_rot: Array,
        scale: float | None,
    ) -> None:
        """Which target joint's position channels carry the root's movement, and its scale."""
        target = self.target
        anchor_t, anchor_s = t_joints[0], s_joints[0]  # the first paired joint is the topmost
        path, j = [], anchor_t
        while j >= 0:
            path.append(j)
            j = int(target.parents[j])
        carrier = next((j for j in reversed(path) if target.position_columns(j) is not None), None)
        self._carrier = carrier
        if carrier is None:
            self.scale = 1.0 if scale is None else float(scale)
            return
        parent = int(target.parents[carrier])
        # The anchor goes where the source's is, scaled (both floors at their origins): the
        # carrier's channels move from their rest values by the anchor's way from its rest.
        above = (t_rot[parent] if parent >= 0 else _EYE).T
        self._carrier_rotation = above @ self.axes.T
        self._carrier_from_rest = above @ t_pos[anchor_t]
        self._carrier_columns = target.position_columns(carrier)
        if scale is not None:
            self.scale = float(scale)
            return
        up = _up(self.source, s_pos)
        s_height = float(np.max((s_pos[anchor_s] - s_pos[s_joints]) @ up))
        t_height = float(np.max((self.axes @ (t_pos[anchor_t] - t_pos[t_joints]).T).T @ up))
        size = float(np.ptp(s_pos, axis=0).max()) or 1.0
        if s_height > 0.1 * size and t_height > 0:
            self.scale = t_height / s_height
            return
        ratios = [float(np.linalg.norm(u) / np.linalg.norm(v)) for _, _, u, v in self._links]
        self.scale = float(np.median(ratios)) if ratios else 1.0

    # -- solving --------------------------------------------------------------------------------
    @property
    def has_root_motion(self) -> bool:
        """Whether the character has position channels that carry the root's movement."""
        return self._carrier is not None

    def __call__(self, motion: Motion) -> Motion:
        """``motion`` on the character, at :attr:`fps` (the source's rate when None).

        Raises:
            MotionError: ``motion`` is not on the source skeleton.
        """
        self._check(motion)
        channels = self.solve(motion.channels)
        cols = self._rotation_columns
        channels[:, cols] = _unwrap(channels[:, cols], None)
        out = Motion(self.target, channels, motion.frame_time)
        if self.fps is not None and not same_rate(self.fps, out.fps):
            out = resample(out, self.fps)
        return out

    def stream(self) -> RetargetStream:
        """A stream: frames retargeted as they come (at their own rate)."""
        return RetargetStream(self)

    def _check(self, motion: Motion) -> None:
        if motion.skeleton is not self.source and not motion.skeleton.same_structure(self.source):
            raise MotionError(
                f"motion of {motion.skeleton.n_joints} joints is not on the skeleton this "
                f"retargeter was made for ({self.source.n_joints} joints, "
                f"{', '.join(self.source.names[:3])}, ...)"
            )

    def solve(self, channels: NDArray[np.floating]) -> Array:
        """Source channels ``(F, C_source)`` -> target channels ``(F, C_target)``.

        The Euler angles are each in their principal range, not unwrapped across frames.
        """
        channels = np.asarray(channels, dtype=np.float64)
        out = np.tile(self._rest_channels, (len(channels), 1))
        for start in range(0, len(channels), _BATCH):
            part = slice(start, start + _BATCH)
            out[part] = self._solve(channels[part], out[part])
        return out

    def _solve(self, channels: Array, out: Array) -> Array:
        # Rotations are entries first, (3, 3, joints, frames): see rotations.euler_to_entries.
        rotations, translations = self._source_fk(channels)
        spans = self._source_fk.spans(rotations, translations)  # (3, P + 1, F)
        turn = np.einsum("ilmf,ljm->ijmf", rotations[:, :, self._fk_slots], self._align)
        prim, _, u, _ = self._primary
        if len(prim):
            now = np.einsum("ijpf,jp->ipf", turn[:, :, prim], u)
            want = spans[:, :-1]
            turn[:, :, prim] = np.einsum("ilpf,ljpf->ijpf", _swing(now, want), turn[:, :, prim])
        if self._turn_axes:  # into the target's world
            turn = np.einsum("li,lmnf,mj->ijnf", self.axes, turn, self.axes)
        eye = np.broadcast_to(_EYE[:, :, None, None], (3, 3, 1, turn.shape[-1]))
        above = np.concatenate([eye, turn], axis=2)[:, :, self._parent_owner]
        local = np.einsum("limf,ljmf->ijmf", above, turn)
        if not self._zero_rest:
            local = np.einsum("lim,ljmf,jkm->ikmf", self._rest_parent, local, self._rest_own)
        for order, slots, columns in self._euler:
            out[:, columns] = entries_to_euler(local[:, :, slots], order).T
        if self._carrier is not None:
            wanted = self.scale * (self._carrier_rotation @ spans[:, -1])
            shift = wanted - self._carrier_from_rest[:, None]
            out[:, self._carrier_columns] = out[:, self._carrier_columns] + shift.T
        return out

    # -- checking -------------------------------------------------------------------------------
    def agreement(self, source: Motion, target: Motion) -> BoneAgreement:
        """Cosines between the source's and the target's world bone directions, frame by frame.

        ``target`` must have ``source``'s frames (retargeted without a rate change).
        """
        from cospeech.motion.kinematics import joint_positions

        s_pos, t_pos = joint_positions(source), joint_positions(target)
        if len(s_pos) != len(t_pos):
            raise ValueError(f"{len(s_pos)} source frames, {len(t_pos)} target frames")
        chains = {(int(m), int(c)) for m, c in zip(self._primary[0], self._primary[3], strict=True)}
        found: tuple[dict[str, float], dict[str, float]] = ({}, {})
        cosines: tuple[list[Array], list[Array]] = ([], [])
        for a, m, _, _ in self._links:
            ta, tm = self._slots_t[a], self._slots_t[m]
            sa, sm = self._slots_s[a], self._slots_s[m]
            d_t = (t_pos[:, tm] - t_pos[:, ta]) @ self.axes.T
            d_s = s_pos[:, sm] - s_pos[:, sa]
            cos = np.sum(d_t * d_s, -1) / (
                np.linalg.norm(d_t, axis=-1) * np.linalg.norm(d_s, axis=-1)
            )
            kind = 0 if (a, m) in chains else 1
            found[kind][f"{self.target.names[ta]}->{self.target.names[tm]}"] = float(cos.mean())
            cosines[kind].append(cos)
        means = [float(np.mean(c)) if c else float("nan") for c in cosines]
        return BoneAgreement(means[0], found[0], means[1], found[1])


class RetargetStream:
    """Frames of a stream retargeted as they come; the Euler angles unwrapped across pieces."""

    def __init__(self, retargeter: Retargeter) -> None:
        self.retargeter = retargeter
        self._last: Array | None = None

    def push(self, motion: Motion) -> Motion:
        """The frames of ``motion`` (on the source skeleton) on the character."""
        r = self.retargeter
        r._check(motion)
        channels = r.solve(motion.channels)
        if len(channels):
            cols = r._rotation_columns
            angles = _unwrap(channels[:, cols], self._last)
            channels[:, cols] = angles
            self._last = angles[-1].copy()
        return Motion(r.target, channels, motion.frame_time)


class _SourceKinematics:
    """World rotations and positions of the source joints a map needs.

    The joints are kept sorted by depth, so that a level of the hierarchy is one contiguous
    block computed from the block before it (one product per level, not per joint).
    """

    def __init__(self, skeleton: Skeleton, joints: list[int]) -> None:
        parents = skeleton.parents.tolist()
        depth: dict[int, int] = {}
        for j in joints:
            depth[j] = 0 if parents[j] < 0 else depth[parents[j]] + 1
        order = sorted(joints, key=lambda j: (depth[j], j))
        #: Where each needed joint lies in the arrays returned.
        self.where = {j: k for k, j in enumerate(order)}
        self.parent_of = parents
        self.n = len(order)
        self.levels: list[tuple[int, int, NDArray[np.int64]]] = []
        for d in range(max(depth.values(), default=-1) + 1):
            block = [k for k, j in enumerate(order) if depth[j] == d]
            above = np.asarray([self.where.get(parents[order[k]], -1) for k in block])
            self.levels.append((block[0], block[-1] + 1, above))
        groups: dict[str, tuple[list[int], list[list[int]]]] = {}
        for k, j in enumerate(order):
            rotation = skeleton.rotation_order(j)
            if rotation:
                g = groups.setdefault(rotation, ([], []))
                g[0].append(k)
                g[1].append(skeleton.rotation_columns(j))
        self.groups = [(o, np.asarray(ks), np.asarray(cs)) for o, (ks, cs) in groups.items()]
        self.still = [k for k, j in enumerate(order) if not skeleton.rotation_order(j)]
        self.offsets = skeleton.offsets[order]
        moving = [(k, cols) for k, j in enumerate(order) if (cols := skeleton.position_columns(j))]
        self.moving = np.asarray([k for k, _ in moving], dtype=np.int64)
        self.moving_columns = np.asarray([c for _, c in moving], dtype=np.int64).reshape(-1, 3)

    def prepare_spans(self, spans: list[tuple[int | None, int]]) -> None:
        """Sets the vectors :meth:`spans` gives.

        Each is from joint ``upper`` to its descendant ``lower`` (skeleton indices), or with
        ``upper`` None the position of ``lower``.
        """
        rotated: list[tuple[int, int, int]] = []  # (span, rotation of, translation of)
        rooted: list[tuple[int, int]] = []  # (span, translation of a root)
        for v, (upper, lower) in enumerate(spans):
            j = lower
            while j >= 0 and j != upper:
                parent = self.parent_of[j]
                if parent < 0:
                    rooted.append((v, self.where[j]))
                else:
                    rotated.append((v, self.where[parent], self.where[j]))
                j = parent
        self._rotated = (
            np.asarray([t[1] for t in rotated], dtype=np.int64),
            np.asarray([t[2] for t in rotated], dtype=np.int64),
            np.eye(len(spans))[[t[0] for t in rotated]].T.reshape(len(spans), -1),
        )
        self._rooted = (
            np.asarray([t[1] for t in rooted], dtype=np.int64),
            np.eye(len(spans))[[t[0] for t in rooted]].T.reshape(len(spans), -1),
        )

    def spans(self, rotations: Array, translations: Array) -> Array:
        """``(3, V, F)``: each prepared span, a sum of its joints' rotated translations."""
        p, j, into = self._rotated
        terms = np.einsum("ijtf,jtf->itf", rotations[:, :, p], translations[:, j])
        out: Array = np.einsum("itf,vt->ivf", terms, into)
        roots, into_root = self._rooted
        if len(roots):
            out += np.einsum("itf,vt->ivf", translations[:, roots], into_root)
        return out

    def __call__(self, channels: Array) -> tuple[Array, Array]:
        """World rotations ``(3, 3, N, F)`` (entries first), local translations ``(3, N, F)``.

        Joint ``j`` of the skeleton is at ``where[j]``.
        """
        f = len(channels)
        local = np.empty((3, 3, self.n, f))
        local[:, :, self.still] = _EYE[:, :, None, None]
        for rotation, ks, cols in self.groups:
            local[:, :, ks] = euler_to_entries(channels[:, cols].T, rotation)
        trans = np.empty((3, self.n, f))
        trans[:] = self.offsets.T[:, :, None]
        trans[:, self.moving] = channels[:, self.moving_columns].T
        rot = np.empty_like(local)
        lo, hi, _ = self.levels[0]
        rot[:, :, lo:hi] = local[:, :, lo:hi]
        for lo, hi, above in self.levels[1:]:  # each level from the one before it
            np.einsum("ilnf,ljnf->ijnf", rot[:, :, above], local[:, :, lo:hi], out=rot[:, :, lo:hi])
        return rot, trans


def _unwrap(angles: Array, last: Array | None) -> Array:
    """``(F, K)`` angles (degrees) moved by whole turns to within half a turn of the frame before.

    ``last`` is the frame before the first (a stream's), or None.
    """
    before = angles[:1] if last is None else last[None]
    steps = np.diff(angles, axis=0, prepend=before)
    turns = np.cumsum(np.round(steps / 360.0), axis=0)
    return angles - 360.0 * turns


def _swing(a: Array, b: Array) -> Array:
    """Shortest rotations ``(3, 3, ...)``, entries first, taking ``a`` onto ``b`` ``(3, ...)``.

    ``c I + [v]x + v v^T / (1 + c)`` with ``v = a x b``, ``c = a . b`` (unit vectors), written
    out entry by entry; half a turn about an axis across ``a`` where they are opposite.
    """
    a = a / np.sqrt(np.sum(a * a, axis=0))
    b = b / np.sqrt(np.sum(b * b, axis=0))
    x = a[1] * b[2] - a[2] * b[1]
    y = a[2] * b[0] - a[0] * b[2]
    z = a[0] * b[1] - a[1] * b[0]
    c = np.sum(a * b, axis=0)
    opposite = c < -1 + 1e-9
    h = 1.0 / np.where(opposite, 1.0, 1.0 + c)
    out: Array = np.empty((3, 3, *c.shape))
    out[0, 0], out[1, 1], out[2, 2] = c + x * x * h, c + y * y * h, c + z * z * h
    xy, xz, yz = x * y * h, x * z * h, y * z * h
    out[0, 1], out[1, 0] = xy - z, xy + z
    out[0, 2], out[2, 0] = xz + y, xz - y
    out[1, 2], out[2, 1] = yz - x, yz + x
    if opposite.any():
        across = np.moveaxis(a[:, opposite], 0, -1)  # (N, 3)
        side = np.where(np.abs(across[:, :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        n = np.cross(across, side)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        out[:, :, opposite] = np.moveaxis(2 * n[:, :, None] * n[:, None, :] - _EYE, 0, -1)
    return out


def _shortest(a: Array, b: Array) -> Array:
    """The ``(3, 3)`` shortest rotation taking direction ``a`` onto ``b`` (``(3,)`` each)."""
    return _swing(a[:, None], b[:, None])[:, :, 0]


def _rest_alignment(
    primary: tuple[int, Array, Array], others: list[tuple[int, Array, Array]]
) -> Array:
    """The rotation taking a joint's target rest bones onto the source's.

    The primary bone exactly, then the turn about it that best fits the other bones.
    """
    _, u, v = primary
    swing = _shortest(u, v)
    if not others:
        return swing
    axis = v / np.linalg.norm(v)
    num = den = 0.0
    for _, ui, vi in others:
        x, y = swing @ ui, vi
        x, y = x - (x @ axis) * axis, y - (y @ axis) * axis
        num += float(axis @ np.cross(x, y))
        den += float(x @ y)
    angle = np.arctan2(num, den)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    twist = _EYE + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)
    return twist @ swing  # type: ignore[no-any-return]


def _up(skeleton: Skeleton, rest: Array) -> Array:
    """The up direction of a rest pose: hips to head (or neck, or chest), else +Y."""
    frame = _frame(skeleton, rest)
    return frame[:, 1] if frame is not None else np.array([0.0, 1.0, 0.0])


def _frame(skeleton: Skeleton, rest: Array) -> Array | None:
    """Columns left, up, forward of a rest pose, from its roles.

    None where they are missing or degenerate (a zero pose with every bone along one axis).
    """
    roles = find_roles(skeleton).roles
    top = next((roles[r] for r in ("head", "neck") if r in roles), None)
    if "hips" not in roles or top is None:
        return None
    up = rest[top] - rest[roles["hips"]]
    lateral = None
    for part in ("arm", "shoulder", "upleg", "hand", "foot"):
        left, right = roles.get(f"{SIDES[0]}_{part}"), roles.get(f"{SIDES[1]}_{part}")
        if left is not None and right is not None:
            lateral = rest[left] - rest[right]
            break
    if lateral is None or np.linalg.norm(up) == 0:
        return None
    up = up / np.linalg.norm(up)
    lateral = lateral - (lateral @ up) * up
    if np.linalg.norm(lateral) < 1e-3 * np.linalg.norm(rest[top] - rest[roles["hips"]]):
        return None
    lateral /= np.linalg.norm(lateral)
    return np.stack([lateral, up, np.cross(lateral, up)], axis=1)


def _axes(source: Skeleton, s_rest: Array, target: Skeleton, t_rest: Array) -> Array:
    """The rotation from the target's world axes to the source's (identity when unknown).

    Snapped to a signed permutation of the axes when within ~35 degrees of one.
    """
    fs, ft = _frame(source, s_rest), _frame(target, t_rest)
    if fs is None or ft is None:
        return np.eye(3)
    w: Array = fs @ ft.T
    snapped = np.where(np.abs(w) > 0.82, np.sign(w), 0.0)
    one_each = np.all(np.abs(snapped).sum(axis=0) == 1) and np.all(np.abs(snapped).sum(axis=1) == 1)
    return np.asarray(snapped if one_each and np.linalg.det(snapped) > 0 else w)
