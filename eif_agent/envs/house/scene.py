"""The 2.5D scene model of the embedded simulator.

A house is a set of axis-aligned boxes: wall boxes (structure) and objects,
each object a box with a footprint on the floor plan and a vertical extent.
Small objects rest *on* or *in* a receptacle (``parent_id``); an openable
receptacle hides its contents while closed. The agent lives on a 0.25 m grid
of reachable positions. Everything here is plain data that round-trips
through JSON exactly (``to_dict`` / ``from_dict``), because sessions and
resumable evaluations save and restore it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

from eif_agent.envs.base import Pose

GRID_SIZE = 0.25  # metres between reachable positions, as AI2-THOR's gridSize
WALL_HEIGHT = 2.5  # metres; ProcTHOR samples 2.5-7 m, skewed low
ROOM_TYPES = ("Kitchen", "LivingRoom", "Bedroom", "Bathroom")


def format_object_id(object_type: str, x: float, y: float, z: float) -> str:
    """iTHOR-style objectId: ``Type|+XX.XX|+YY.YY|+ZZ.ZZ`` (zero prints as +00.00)."""

    def part(v: float) -> str:
        v = round(v, 2)
        if v == 0:
            v = 0.0
        sign = "-" if v < 0 else "+"
        return f"{sign}{abs(v):05.2f}"

    return f"{object_type}|{part(x)}|{part(y)}|{part(z)}"


@dataclass
class Room:
    """A rectangular room (procedural houses); rebuilt episode houses may have none."""

    room_id: str
    room_type: str
    x0: float
    z0: float
    x1: float
    z1: float

    def contains(self, x: float, z: float) -> bool:
        return self.x0 <= x <= self.x1 and self.z0 <= z <= self.z1


@dataclass
class WallBox:
    """A box of structure (wall, wall above a door); never interactable."""

    x0: float
    z0: float
    x1: float
    z1: float
    y0: float = 0.0
    y1: float = WALL_HEIGHT


@dataclass
class SceneObject:
    """One object: an axis-aligned box plus AI2-THOR state flags.

    ``x``, ``z`` is the footprint centre, ``y`` the bottom; ``size_*`` are the
    box extents in world axes. ``facing`` is the yaw (degrees) its front looks
    towards, used for open receptacles and interaction poses.
    """

    object_id: str
    object_type: str
    x: float
    z: float
    y: float
    size_x: float
    size_y: float
    size_z: float
    facing: float = 0.0
    parent_id: str | None = None
    room_id: str | None = None
    is_open: bool = False
    is_toggled: bool = False
    is_sliced: bool = False
    is_dirty: bool = False
    is_cooked: bool = False
    is_filled: bool = False
    is_broken: bool = False
    is_used_up: bool = False
    temperature: str = "RoomTemp"
    is_picked_up: bool = False
    removed: bool = False  # replaced by its slices; kept for metadata continuity

    @property
    def top(self) -> float:
        return self.y + self.size_y

    def footprint(self) -> tuple[float, float, float, float]:
        hx, hz = self.size_x / 2.0, self.size_z / 2.0
        return (self.x - hx, self.z - hz, self.x + hx, self.z + hz)

    def contains_xz(self, x: float, z: float, margin: float = 0.0) -> bool:
        x0, z0, x1, z1 = self.footprint()
        return x0 - margin <= x <= x1 + margin and z0 - margin <= z <= z1 + margin

    def distance_xz(self, x: float, z: float) -> float:
        """Horizontal distance from (x, z) to the nearest point of the footprint."""
        x0, z0, x1, z1 = self.footprint()
        dx = max(x0 - x, 0.0, x - x1)
        dz = max(z0 - z, 0.0, z - z1)
        return float((dx * dx + dz * dz) ** 0.5)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SceneObject:
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names})


@dataclass
class House:
    """A whole house: structure, objects in their initial state, reachable grid, spawn."""

    house_id: str
    bounds: tuple[float, float, float, float]  # x0, z0, x1, z1 of the floor
    rooms: list[Room]
    walls: list[WallBox]
    objects: list[SceneObject]
    reachable: list[tuple[float, float]]
    start: Pose
    source: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # plain floats, so repr and JSON never show numpy scalars
        self.bounds = tuple(float(v) for v in self.bounds)  # type: ignore[assignment]

    def object(self, object_id: str) -> SceneObject:
        for obj in self.objects:
            if obj.object_id == object_id:
                return obj
        raise KeyError(object_id)

    def room_at(self, x: float, z: float) -> Room | None:
        for room in self.rooms:
            if room.contains(x, z):
                return room
        return None

    def to_dict(self) -> dict[str, Any]:
        return {
            "house_id": self.house_id,
            "bounds": list(self.bounds),
            "rooms": [asdict(r) for r in self.rooms],
            "walls": [asdict(w) for w in self.walls],
            "objects": [o.to_dict() for o in self.objects],
            "reachable": [list(p) for p in self.reachable],
            "start": self.start.to_dict(),
            "source": self.source,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> House:
        return cls(
            house_id=str(data["house_id"]),
            bounds=tuple(float(v) for v in data["bounds"]),  # type: ignore[arg-type]
            rooms=[Room(**r) for r in data["rooms"]],
            walls=[WallBox(**w) for w in data["walls"]],
            objects=[SceneObject.from_dict(o) for o in data["objects"]],
            reachable=[(float(p[0]), float(p[1])) for p in data["reachable"]],
            start=Pose.from_dict(data["start"]),
            source=dict(data.get("source", {})),
        )
