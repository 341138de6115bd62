"""The mutable state of one episode: objects, containment, the hand, ALFRED's sets.

Kept apart from the environment (poses, rendering, action dispatch) so the
interaction rules can be read and tested as plain functions over a ``World``.
Containment is stored once, as each object's ``parent_id``; the reverse
relation (``receptacleObjectIds``) is derived, so the two can never disagree.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace
from typing import Any

from eif_agent.envs.house.catalog import Catalog, ObjectSpec, default_catalog
from eif_agent.envs.house.scene import House, SceneObject

INSIDE_FLOOR = 0.05  # metres between an "in" receptacle's bottom and its contents
#: Receptacle types whose contents the paper's wrapper counts as cleaned, heated and cooled.
EVER_IN_TYPES = frozenset({"SinkBasin", "Microwave", "Fridge"})


class World:
    """Objects by id (in a stable order), instance ids, held object, composite-effect sets."""

    def __init__(self, house: House, catalog: Catalog | None = None) -> None:
        self.house = house
        self.catalog = catalog or default_catalog()
        self.objects: dict[str, SceneObject] = {o.object_id: replace(o) for o in house.objects}
        self.instance_ids: dict[str, int] = {oid: i + 1 for i, oid in enumerate(self.objects)}
        self.held: str | None = None
        # ALFRED's wrapper tracks these itself rather than reading Unity state.
        self.cleaned: set[str] = set()
        self.heated: set[str] = set()
        self.cooled: set[str] = set()
        # Which EVER_IN_TYPES each object was ever inside (directly or in a container
        # there), for the paper's lax goal rules; physics never reads it.
        self.ever_in: dict[str, set[str]] = {}
        self.version = 0  # bumped on every change that affects geometry or metadata
        self._children: dict[str, list[str]] | None = None
        self.record_containment()  # what starts inside counts too, as in the paper's wrapper
        self._chill_fridge_contents()

    def _chill_fridge_contents(self) -> None:
        """What a house starts with inside a fridge is cold: "the chilled tomato from the fridge".

        Physically the fridge has been cooling it all along, so it counts as
        cooled (temperature Cold) from the start, without a close-open cycle.
        """
        for obj in self.objects.values():
            parent_id = obj.parent_id
            while parent_id is not None:
                parent = self.objects.get(parent_id)
                if parent is None:
                    break
                if parent.object_type == "Fridge":
                    obj.temperature = "Cold"
                    self.cooled.add(obj.object_id)
                    break
                parent_id = parent.parent_id

    # ------------------------------------------------------------------ queries
    def spec(self, obj: SceneObject | str) -> ObjectSpec:
        otype = obj.object_type if isinstance(obj, SceneObject) else self.objects[obj].object_type
        return self.catalog.get(otype)

    def children(self, object_id: str) -> list[str]:
        if self._children is None:
            index: dict[str, list[str]] = {}
            for obj in self.objects.values():
                if obj.parent_id is not None and not obj.removed:
                    index.setdefault(obj.parent_id, []).append(obj.object_id)
            self._children = index
        return self._children.get(object_id, [])

    def descendants(self, object_id: str) -> list[str]:
        out: list[str] = []
        stack = list(self.children(object_id))
        while stack:
            oid = stack.pop()
            out.append(oid)
            stack.extend(self.children(oid))
        return out

    def ancestors(self, object_id: str) -> list[str]:
        """What encloses or carries ``object_id``: its receptacle, that one's, and so on up."""
        out: list[str] = []
        parent_id = self.objects[object_id].parent_id
        while parent_id is not None:
            out.append(parent_id)
            parent_id = self.objects[parent_id].parent_id
        return out

    def is_hidden(self, obj: SceneObject) -> bool:
        """Not drawn: held, replaced by slices, or inside a closed openable receptacle."""
        if obj.is_picked_up or obj.removed:
            return True
        parent_id = obj.parent_id
        while parent_id is not None:
            parent = self.objects[parent_id]
            if parent.is_picked_up:
                return True
            pspec = self.catalog.get(parent.object_type)
            if pspec.openable and pspec.contain == "in" and not parent.is_open:
                return True
            parent_id = parent.parent_id
        return False

    def in_hand_or_carried(self, object_id: str) -> bool:
        oid: str | None = object_id
        while oid is not None:
            if self.objects[oid].is_picked_up:
                return True
            oid = self.objects[oid].parent_id
        return False

    def rest_height(self, receptacle: SceneObject) -> float:
        """The height a put object's bottom comes to rest at.

        Inside an "in" receptacle, just above its floor; but a basin (a part
        that does not open: SinkBasin, BathtubBasin) is drawn as a solid slab
        at the bottom of its sink, and an object put inside that slab would be
        hidden from every viewpoint (a flat cloth showed only a 4 mm sliver), so
        its contents rest on the slab instead.
        """
        spec = self.catalog.get(receptacle.object_type)
        if spec.contain == "in" and spec.kind == "part" and not spec.openable:
            return receptacle.top
        if spec.contain == "in":
            return receptacle.y + min(INSIDE_FLOOR, 0.2 * receptacle.size_y)
        return receptacle.top

    # ---------------------------------------------------------------- mutation
    def touch(self) -> None:
        self.version += 1
        self._children = None

    def move_subtree(self, object_id: str, dx: float, dy: float, dz: float) -> None:
        for oid in [object_id, *self.descendants(object_id)]:
            o = self.objects[oid]
            o.x, o.y, o.z = round(o.x + dx, 4), round(o.y + dy, 4), round(o.z + dz, 4)

    def record_containment(self, object_ids: Iterable[str] | None = None) -> None:
        """Add to ``ever_in`` every EVER_IN_TYPES receptacle enclosing each object (all by default).

        Called wherever containment changes (a put, new slices), so the record is
        monotone: taking an object out again never erases it.
        """
        for oid in self.objects if object_ids is None else object_ids:
            for parent_id in self.ancestors(oid):
                parent = self.objects[parent_id]
                if parent.object_type in EVER_IN_TYPES:
                    self.ever_in.setdefault(oid, set()).add(parent.object_type)

    def add_object(self, obj: SceneObject) -> None:
        self.objects[obj.object_id] = obj
        self.instance_ids[obj.object_id] = max(self.instance_ids.values(), default=0) + 1
        self.touch()

    # ------------------------------------------------------------- (de)serialise
    def to_dict(self) -> dict[str, Any]:
        return {
            "objects": [o.to_dict() for o in self.objects.values()],
            "instance_ids": dict(self.instance_ids),
            "held": self.held,
            "cleaned": sorted(self.cleaned),
            "heated": sorted(self.heated),
            "cooled": sorted(self.cooled),
            "ever_in": {oid: sorted(types) for oid, types in sorted(self.ever_in.items())},
        }

    def load_dict(self, data: dict[str, Any]) -> None:
        self.objects = {o["object_id"]: SceneObject.from_dict(o) for o in data["objects"]}
        self.instance_ids = {str(k): int(v) for k, v in data["instance_ids"].items()}
        self.held = data["held"]
        self.cleaned = set(data["cleaned"])
        self.heated = set(data["heated"])
        self.cooled = set(data["cooled"])
        if "ever_in" in data:  # states saved before the record existed keep the initial one
            self.ever_in = {str(k): set(v) for k, v in data["ever_in"].items()}
        self.record_containment()
        self.touch()
