"""Object memory: every object instance the agent has seen, where, how big, and since when.

The planner reasons over objects, not cells ("open Fridge_1, take Egg_1"),
so the map keeps one track per instance id the segmentation reports. The
embedded simulator's segmentation stand-in gives stable objectIds; with a real
detector the key would be a tracker's id and nothing here would change.

A track holds running sums and bounds of the instance's points over every
frame it was seen in: the min/max of their x and z is its footprint, of their
y its height range, and the mean of their (x, z) its ``centroid``. The
footprint only covers the sides that were seen (the back of a fridge never
is), which is what an agent can know.

Position: ``x, z`` is the centre of the seen footprint, not the centroid.
Pixels crowd on the faces nearest the camera, so the centroid of a sofa seen
from the front sits on its front face: over six generated houses after a
look-around, the centroid was 15 cm from the true centre at the median (38 cm
at p90), the footprint centre 0.3 cm (17 cm at p90, where a side stayed hidden).

Handles such as ``Apple_1`` are numbered per class in order of first sight
and never reused, so a prompt can name an object briefly and the name stays
the same for the whole episode, even after :meth:`ObjectMemory.forget`.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from eif_agent.envs.base import Observation
from eif_agent.envs.house.catalog import default_catalog
from eif_agent.errors import UnknownObjectTypeError

#: Openable receptacle classes whose contents are hidden until opened: the catalog's openable
#: "in" containers (a fixed list of six missed the Toilet, the ClothesDryer and the WashingMachine,
#: so a cloth seen in an opened toilet was never known to be in it).
OPENABLE_RECEPTACLES = frozenset(
    spec.name for spec in default_catalog() if spec.openable and spec.contain == "in"
)

#: Lidless fixed containers whose floor shows only from close by (a garbage can, a bathtub): the
#: session "opens" one by looking in from above, and what it then sees within lies in it.
DEEP_OPEN_TOPS = frozenset(spec.name for spec in default_catalog() if spec.deep_open_top)
#: Receptacles whose insides the agent looks into, by opening them or from above.
LOOK_IN_RECEPTACLES = OPENABLE_RECEPTACLES | DEEP_OPEN_TOPS

#: Openable receptacles that are carried about (a Box): they can stand inside another one.
CARRIED_OPENABLES = frozenset(name for name in OPENABLE_RECEPTACLES if default_catalog().get(name).pickupable)

#: An object seen with points this far (m) outside its remembered footprint has moved: start over.
MOVE_MARGIN_M = 0.3

#: Containment tolerance (m) when deciding an object lies inside an opened receptacle.
INSIDE_MARGIN_M = 0.05

#: Points that give confidence 1 − 1/e; a detector stand-in has no score, pixel evidence is the proxy.
CONFIDENCE_POINTS = 100.0


@dataclass(frozen=True)
class KnownObject:
    """What the agent knows of one object instance (a snapshot; the memory keeps updating)."""

    object_id: str
    object_type: str
    x: float
    z: float
    footprint: tuple[float, float, float, float]  # x0, z0, x1, z1 of the points seen
    y_range: tuple[float, float]
    last_seen: int
    inside_opened_receptacle: bool
    n_points: int
    handle: str = ""
    first_seen: int = 0
    confidence: float = 0.0
    receptacle_id: str | None = None  # the opened receptacle it was seen inside
    centroid: tuple[float, float] = (0.0, 0.0)  # mean (x, z) of its points

    def to_dict(self) -> dict[str, Any]:
        return {
            "object_id": self.object_id, "object_type": self.object_type, "handle": self.handle,
            "x": self.x, "z": self.z, "footprint": list(self.footprint), "y_range": list(self.y_range),
            "first_seen": self.first_seen, "last_seen": self.last_seen, "n_points": self.n_points,
            "confidence": self.confidence, "inside_opened_receptacle": self.inside_opened_receptacle,
            "receptacle_id": self.receptacle_id, "centroid": list(self.centroid),
        }


@dataclass
class _Track:
    """Mutable running statistics of one instance."""

    object_id: str
    object_type: str
    handle: str
    first_seen: int
    last_seen: int = -1
    n: int = 0
    sum_x: float = 0.0
    sum_z: float = 0.0
    lo: list[float] = field(default_factory=lambda: [math.inf, math.inf, math.inf])  # x, y, z
    hi: list[float] = field(default_factory=lambda: [-math.inf, -math.inf, -math.inf])

    @property
    def center(self) -> tuple[float, float]:
        return ((self.lo[0] + self.hi[0]) / 2.0, (self.lo[2] + self.hi[2]) / 2.0)

    def reset(self) -> None:
        self.n, self.sum_x, self.sum_z = 0, 0.0, 0.0
        self.lo = [math.inf, math.inf, math.inf]
        self.hi = [-math.inf, -math.inf, -math.inf]

    def far_from(self, lo: np.ndarray, hi: np.ndarray, margin: float) -> bool:
        """True when the new box (x, z) misses the remembered footprint grown by ``margin``."""
        if self.n == 0:
            return False
        return bool(
            lo[0] > self.hi[0] + margin or hi[0] < self.lo[0] - margin
            or lo[2] > self.hi[2] + margin or hi[2] < self.lo[2] - margin
        )


def _movable(object_type: str) -> bool:
    """Whether objects of this class can be carried elsewhere (unknown classes: assume so).

    Only those may "move": a sofa first seen from the front and later from the
    back shows two faces a metre apart, which is more of the same sofa.
    """
    try:
        return bool(default_catalog().get(object_type).pickupable)
    except UnknownObjectTypeError:
        return True


def instance_extents(
    m: np.ndarray, n_instances: int, x: np.ndarray, y: np.ndarray, z: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-instance point count, sum of x, sum of z, min (x, y, z) and max (x, y, z).

    ``m`` is each point's instance index in ``[0, n_instances)``. Counts and
    sums are bincounts; bounds come from one sort by instance (a linear radix
    sort when the index fits 16 bits) and ``reduceat``, which beats
    ``np.minimum.at`` by an order of magnitude.
    """
    counts = np.bincount(m, minlength=n_instances)
    sx = np.bincount(m, weights=x, minlength=n_instances)
    sz = np.bincount(m, weights=z, minlength=n_instances)
    lo = np.full((n_instances, 3), np.inf, np.float32)
    hi = np.full((n_instances, 3), -np.inf, np.float32)
    if m.size:
        key = m.astype(np.uint16) if n_instances < 65536 else m
        order = np.argsort(key, kind="stable")
        present = np.flatnonzero(counts)
        starts = np.concatenate([[0], np.cumsum(counts[present])[:-1]])
        for j, col in enumerate((x, y, z)):
            s = col[order]
            lo[present, j] = np.minimum.reduceat(s, starts)
            hi[present, j] = np.maximum.reduceat(s, starts)
    return counts, sx, sz, lo, hi


class ObjectMemory:
    """Per-instance tracks keyed by objectId, with stable short handles (``Apple_1``)."""

    def __init__(self) -> None:
        self._tracks: dict[str, _Track] = {}
        self._handles: dict[str, str] = {}  # objectId -> handle (kept after forget)
        self._by_handle: dict[str, str] = {}  # handle -> objectId
        self._per_class: dict[str, int] = {}
        self._opened: set[str] = set()

    # ------------------------------------------------------------ updating
    def handle_of(self, object_id: str) -> str:
        """The short handle of an objectId, assigning the next one of its class on first sight."""
        handle = self._handles.get(object_id)
        if handle is None:
            cls = Observation.class_of(object_id)
            n = self._per_class.get(cls, 0) + 1
            self._per_class[cls] = n
            handle = f"{cls}_{n}"
            self._handles[object_id] = handle
            self._by_handle[handle] = object_id
        return handle

    def object_id_of(self, handle: str) -> str | None:
        """The objectId behind a handle (``Apple_1``), or None when unknown."""
        return self._by_handle.get(handle)

    def observe(
        self,
        step: int,
        object_ids: list[str],
        counts: np.ndarray,
        sum_x: np.ndarray,
        sum_z: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
    ) -> int:
        """Fold one frame's per-instance statistics (see :func:`instance_extents`) into the tracks.

        A pickupable instance whose new points lie more than :data:`MOVE_MARGIN_M`
        from its remembered footprint has been moved (put down elsewhere): its
        statistics restart from this frame. Returns the number of instances seen.
        """
        seen = 0
        for i in np.flatnonzero(counts):
            oid = object_ids[i]
            track = self._tracks.get(oid)
            if track is None:
                track = _Track(oid, Observation.class_of(oid), self.handle_of(oid), first_seen=step)
                self._tracks[oid] = track
            elif _movable(track.object_type) and track.far_from(lo[i], hi[i], MOVE_MARGIN_M):
                track.reset()
            track.n += int(counts[i])
            track.sum_x += float(sum_x[i])
            track.sum_z += float(sum_z[i])
            track.lo = [min(a, float(b)) for a, b in zip(track.lo, lo[i], strict=True)]
            track.hi = [max(a, float(b)) for a, b in zip(track.hi, hi[i], strict=True)]
            track.last_seen = step
            seen += 1
        return seen

    def observe_points(
        self, step: int, object_ids: list[str], m: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray
    ) -> int:
        """:meth:`observe` from raw points: ``m[i]`` indexes ``object_ids`` for point i."""
        return self.observe(step, object_ids, *instance_extents(m, len(object_ids), x, y, z))

    def place(self, step: int, object_id: str, lo: tuple[float, float, float],
              hi: tuple[float, float, float]) -> None:
        """Track an object the agent itself put down but has not seen since (one point's weight).

        Why: a put into a receptacle the camera cannot see into (a microwave in
        a niche, shown only by one edge) leaves the object unmapped, and the
        agent would forget where its own bread is. The agent knows where it
        put it; the first frame that shows the object replaces this guess
        (a point outside the box by :data:`MOVE_MARGIN_M` restarts the track).
        """
        track = self._tracks.get(object_id)
        if track is not None and track.n > 0:
            return  # already seen where it landed
        track = _Track(object_id, Observation.class_of(object_id), self.handle_of(object_id), first_seen=step)
        track.n, track.last_seen = 1, step
        track.lo, track.hi = [float(v) for v in lo], [float(v) for v in hi]
        track.sum_x, track.sum_z = (lo[0] + hi[0]) / 2.0, (lo[2] + hi[2]) / 2.0
        self._tracks[object_id] = track

    def note_opened(self, object_id: str) -> None:
        """Record that the agent opened ``object_id`` (call after a successful OpenObject), or looked
        into a lidless one from above (:data:`DEEP_OPEN_TOPS`).

        Objects seen within its footprint and height range then report
        ``inside_opened_receptacle``. The fact is sticky: closing the fridge
        again does not move the egg out of it.
        """
        self._opened.add(object_id)

    @property
    def opened(self) -> frozenset[str]:
        return frozenset(self._opened)

    def forget(self, object_id: str) -> bool:
        """Drop an object's track (after a pickup it is no longer where it was seen).

        The handle stays reserved, so the object keeps its name when it is
        seen again after being put down. Returns whether a track existed.
        """
        return self._tracks.pop(object_id, None) is not None

    # ------------------------------------------------------------- queries
    def __len__(self) -> int:
        return len(self._tracks)

    def __contains__(self, object_id: object) -> bool:
        return object_id in self._tracks

    def get(self, key: str) -> KnownObject | None:
        """The object with this objectId or handle, or None."""
        oid = self._by_handle.get(key, key)
        track = self._tracks.get(oid)
        return None if track is None else self._snapshot(track)

    def footprint(self, key: str) -> tuple[float, float, float, float] | None:
        """The seen (x0, z0, x1, z1) of the object with this objectId or handle, or None.

        Why not :meth:`get`: a snapshot also looks up the opened receptacle
        that holds the object, and callers that run on every frame (the
        session's sightings) need only the bounds.
        """
        track = self._tracks.get(self._by_handle.get(key, key))
        if track is None or track.n == 0:
            return None
        return (track.lo[0], track.lo[2], track.hi[0], track.hi[2])

    def _container(self, track: _Track) -> str | None:
        """The innermost opened receptacle whose seen box contains this object's position and height, if any.

        A fixed openable receptacle is never inside another (a drawer's box
        overlaps the cabinet it is built into), but a carried one is: a box
        seen in an opened cabinet is in it, and closing the cabinet hides it
        (val_long_large_s17:7). Innermost: a book in that box is in the box.
        """
        if track.n == 0 or (track.object_type in LOOK_IN_RECEPTACLES and track.object_type not in CARRIED_OPENABLES):
            return None
        x, z = track.center
        m = INSIDE_MARGIN_M
        best: tuple[float, str] | None = None
        for rid in sorted(self._opened):
            rec = self._tracks.get(rid)
            if rec is None or rid == track.object_id or rec.object_type not in LOOK_IN_RECEPTACLES or rec.n == 0:
                continue
            if (rec.lo[0] - m <= x <= rec.hi[0] + m and rec.lo[2] - m <= z <= rec.hi[2] + m
                    and track.lo[1] >= rec.lo[1] - m and track.hi[1] <= rec.hi[1] + m):
                area = (rec.hi[0] - rec.lo[0]) * (rec.hi[2] - rec.lo[2])
                if best is None or area < best[0]:
                    best = (area, rid)
        return None if best is None else best[1]

    def _snapshot(self, t: _Track) -> KnownObject:
        rid = self._container(t)
        x, z = t.center
        return KnownObject(
            object_id=t.object_id,
            object_type=t.object_type,
            x=x,
            z=z,
            footprint=(t.lo[0], t.lo[2], t.hi[0], t.hi[2]),
            y_range=(t.lo[1], t.hi[1]),
            last_seen=t.last_seen,
            inside_opened_receptacle=rid is not None,
            n_points=t.n,
            handle=t.handle,
            first_seen=t.first_seen,
            confidence=1.0 - math.exp(-t.n / CONFIDENCE_POINTS),
            receptacle_id=rid,
            centroid=(t.sum_x / t.n, t.sum_z / t.n),
        )

    def known_objects(self) -> list[KnownObject]:
        """Every tracked object, in order of first sight."""
        return [self._snapshot(t) for t in self._tracks.values() if t.n > 0]

    def find(self, name: str, near: tuple[float, float] | None = None) -> list[KnownObject]:
        """Objects matching a class name (case-insensitive, catalog aliases too), a handle or an objectId.

        Sorted by distance to ``near`` when given, else in order of first sight.
        """
        key = name.strip()
        direct = self.get(key)
        if direct is not None:
            return [direct]
        wanted = {key.lower()}
        with contextlib.suppress(UnknownObjectTypeError):
            wanted.add(default_catalog().canonical(key).lower())
        out = [self._snapshot(t) for t in self._tracks.values() if t.n > 0 and t.object_type.lower() in wanted]
        if near is not None:
            out.sort(key=lambda o: (o.x - near[0]) ** 2 + (o.z - near[1]) ** 2)
        return out

    def summary(self, max_items: int = 40) -> str:
        """Compact text for prompts: ``Known objects (3): Fridge_1 at (1.2, 3.4); Egg_1 at (1.1, 3.3) in Fridge_1; …``."""
        objs = self.known_objects()
        if not objs:
            return "Known objects (0): none yet."
        parts = []
        for o in objs[:max_items]:
            text = f"{o.handle} at ({o.x:.1f}, {o.z:.1f})"
            if o.receptacle_id is not None:
                text += f" in {self._handles.get(o.receptacle_id, o.receptacle_id)}"
            parts.append(text)
        more = f"; … and {len(objs) - max_items} more" if len(objs) > max_items else ""
        return f"Known objects ({len(objs)}): " + "; ".join(parts) + more + "."

    # -------------------------------------------------------- checkpoints
    def to_dict(self) -> dict[str, Any]:
        """JSON-safe state; :meth:`from_dict` restores it exactly."""
        return {
            "tracks": [
                {"object_id": t.object_id, "object_type": t.object_type, "handle": t.handle,
                 "first_seen": t.first_seen, "last_seen": t.last_seen, "n": t.n,
                 "sum_x": t.sum_x, "sum_z": t.sum_z, "lo": list(t.lo), "hi": list(t.hi)}
                for t in self._tracks.values()
            ],
            "handles": dict(self._handles),
            "per_class": dict(self._per_class),
            "opened": sorted(self._opened),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ObjectMemory:
        mem = cls()
        mem._handles = {str(k): str(v) for k, v in data["handles"].items()}
        mem._by_handle = {v: k for k, v in mem._handles.items()}
        mem._per_class = {str(k): int(v) for k, v in data["per_class"].items()}
        mem._opened = set(data["opened"])
        for d in data["tracks"]:
            t = _Track(d["object_id"], d["object_type"], d["handle"], int(d["first_seen"]), int(d["last_seen"]),
                       int(d["n"]), float(d["sum_x"]), float(d["sum_z"]),
                       [float(v) for v in d["lo"]], [float(v) for v in d["hi"]])
            mem._tracks[t.object_id] = t
        return mem
