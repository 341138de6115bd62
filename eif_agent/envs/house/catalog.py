"""The object catalog: every object type the simulator knows, with affordances.

The data lives in ``data/catalog.json`` (package data), derived by
``scripts/build_catalog.py`` from ProcTHOR's public asset database (median
bounding boxes, majority affordances) and ALFRED's constant tables (which
receptacle accepts which object). Keeping it as data, not code, means a new
object type is one JSON entry.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from eif_agent.errors import UnknownObjectTypeError

#: A sink or a bathtub named as a place to put things means its basin (ALFRED's and FILM's convention).
BASIN_OF: dict[str, str] = {"sink": "SinkBasin", "bathtub": "BathtubBasin"}


def as_basin(name: str) -> str:
    """``"Sink"`` (any case) → ``"SinkBasin"``, ``"Bathtub"`` → ``"BathtubBasin"``; other names stripped, unchanged."""
    name = name.strip()
    return BASIN_OF.get(name.lower(), name)

#: Openable containers whose lid or flaps are on top (AI2-THOR's cardboard Box and LaundryHamper):
#: opened, they are open-topped, not open at the side their front faces like a fridge or cabinet.
TOP_OPENING_TYPES = frozenset({"Box", "LaundryHamper"})
#: Metres deep a lidless fixed container must be for its floor to hide behind the rim from the usual
#: look (a garbage can 0.56, a bathtub 0.45); a sink basin (0.15) shows its floor from across a room.
DEEP_OPEN_TOP_M = 0.3

Kind = Literal["furniture", "small", "structure", "part"]
Mount = Literal["floor", "wall", "surface", "part"]
Contain = Literal["on", "in"]


@dataclass(frozen=True)
class ObjectSpec:
    """One object type.

    ``size`` is the median (x, y, z) bounding box in metres. ``contain`` says
    whether things rest *on* it (a table) or *in* it (a fridge, a bowl);
    ``receives`` lists the types it accepts (ALFRED's table); ``mount`` says
    where it stands by default: on the floor, on a wall at ``mount_height``,
    on another object's surface, or as a part of its parent (SinkBasin).
    """

    name: str
    kind: Kind
    size: tuple[float, float, float]
    mount: Mount = "floor"
    mount_height: float = 0.0
    pickupable: bool = False
    moveable: bool = False
    receptacle: bool = False
    contain: Contain | None = None
    receives: frozenset[str] = field(default_factory=frozenset)
    openable: bool = False
    toggleable: bool = False
    sliceable: bool = False
    cookable: bool = False
    dirtyable: bool = False
    can_fill: bool = False
    breakable: bool = False
    used_up: bool = False
    heat_source: bool = False
    cold_source: bool = False
    slice_type: str | None = None  # "AppleSliced", "EggCracked"
    slice_count: int = 0
    color: tuple[int, int, int] = (160, 160, 160)
    aliases: tuple[str, ...] = ()

    @property
    def opens_on_top(self) -> bool:
        """Opened, the inside shows from above (a Box's flaps), not through its front."""
        return self.openable and self.name in TOP_OPENING_TYPES

    @property
    def deep_open_top(self) -> bool:
        """A fixed container with no lid, deep enough (:data:`DEEP_OPEN_TOP_M`) that its floor shows only
        from close by, over the rim: a garbage can, a bathtub. "Opening" one is a look in from above."""
        return (self.receptacle and self.contain == "in" and not self.openable and not self.pickupable
                and self.size[1] >= DEEP_OPEN_TOP_M)

    @property
    def is_movable_receptacle(self) -> bool:
        """A receptacle that can be picked up with its contents (Bowl, Pot, ...)."""
        return self.receptacle and self.pickupable

    def accepts(self, object_type: str) -> bool:
        return object_type in self.receives


class Catalog:
    """Lookup of :class:`ObjectSpec` by type name or alias (case-insensitive)."""

    def __init__(self, specs: dict[str, ObjectSpec], source: str = "") -> None:
        self._specs = specs
        self.source = source
        self._index: dict[str, str] = {}
        for name, spec in specs.items():
            self._index[name.lower()] = name
            for alias in spec.aliases:
                self._index[alias.lower()] = name

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name.lower() in self._index

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter(self._specs.values())

    def __len__(self) -> int:
        return len(self._specs)

    def canonical(self, name: str) -> str:
        """The catalog's spelling of a type name or alias; raises if unknown."""
        try:
            return self._index[name.lower()]
        except KeyError:
            raise UnknownObjectTypeError(
                f"object type {name!r} is not in the catalog",
                hint="add it to scripts/build_catalog.py and rebuild data/catalog.json",
            ) from None

    def get(self, name: str) -> ObjectSpec:
        return self._specs[self.canonical(name)]

    def names(self) -> list[str]:
        return sorted(self._specs)

    def receptacles_for(self, object_type: str) -> list[str]:
        """Receptacle types that accept ``object_type``."""
        return sorted(s.name for s in self._specs.values() if object_type in s.receives)


def _spec_from_json(entry: dict[str, Any]) -> ObjectSpec:
    data = dict(entry)
    data["size"] = tuple(float(v) for v in data["size"])
    data["receives"] = frozenset(data.get("receives", ()))
    data["color"] = tuple(int(v) for v in data.get("color", (160, 160, 160)))
    data["aliases"] = tuple(data.get("aliases", ()))
    return ObjectSpec(**data)


def load_catalog(path: str | Path | None = None) -> Catalog:
    """Read a catalog file (the packaged one by default)."""
    if path is None:
        text = resources.files("eif_agent.envs.house").joinpath("data/catalog.json").read_text()
        source = "package:eif_agent/envs/house/data/catalog.json"
    else:
        text = Path(path).read_text()
        source = str(path)
    raw = json.loads(text)
    specs = {entry["name"]: _spec_from_json(entry) for entry in raw["types"]}
    return Catalog(specs, source=source)


@lru_cache(maxsize=1)
def default_catalog() -> Catalog:
    """The packaged catalog, loaded once per process."""
    return load_catalog()
