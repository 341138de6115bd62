"""``HouseEnv``: the embedded simulator behind the :class:`~eif_agent.envs.base.Env` protocol.

One episode = one :class:`House` plus a mutable :class:`World`. Each step
validates the call (programming mistakes raise), applies the action's rule
(ordinary failures are returned), re-renders the egocentric frames and
returns an :class:`Observation`. Visibility follows AI2-THOR: an object is
``visible`` when it shows in the current frame *and* lies within
``visibility_distance`` (1.5 m) of the agent's vertical axis; interactions
require exactly that.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from typing import Any, overload

import numpy as np

from eif_agent.envs.base import (
    ACTIONS,
    INTERACTION_ACTIONS,
    CameraIntrinsics,
    Observation,
    Pose,
    validate_action,
)
from eif_agent.envs.house import interactions
from eif_agent.envs.house.catalog import Catalog, default_catalog
from eif_agent.envs.house.geometry import build_scene_arrays
from eif_agent.envs.house.navgrid import blocker_name, snap
from eif_agent.envs.house.render import BoxRenderer, Frame, SceneArrays
from eif_agent.envs.house.scene import GRID_SIZE, House
from eif_agent.envs.house.world import World
from eif_agent.errors import InvalidArgumentError, InvalidStateError

CAMERA_HEIGHT = 1.576  # metres: ProcTHOR's agent y (0.901) + camera offset (0.675)
VISIBILITY_DISTANCE = 1.5  # metres, AI2-THOR's default visibilityDistance
HORIZON_LIMITS = (-30.0, 60.0)  # degrees; up is negative
STATE_FORMAT = "eif-house-state/1"
AGENT_Y = 0.9


class _ObjectMetadata(Sequence[dict[str, Any]]):
    """AI2-THOR's per-object metadata, completed only when someone reads it.

    The agent never needs it (it is ground truth), so a step should not pay
    for a hundred dicts. The static part is a snapshot taken when the world
    last changed (shared, never mutated); the per-step part (``visible``,
    ``distance``) is filled in on first access from this observation's pose,
    so an old observation keeps describing the moment it was taken.
    """

    def __init__(self, static: list[dict[str, Any]], visible: frozenset[str], pose: Pose) -> None:
        self._static = static
        self._visible = visible
        self._pose = pose
        self._items: list[dict[str, Any]] | None = None

    def _list(self) -> list[dict[str, Any]]:
        if self._items is None:
            px, pz = self._pose.x, self._pose.z
            items = []
            for entry in self._static:
                d = dict(entry)
                c, size = entry["axisAlignedBoundingBox"]["center"], entry["axisAlignedBoundingBox"]["size"]
                dx = max(abs(px - c["x"]) - size["x"] / 2.0, 0.0)
                dz = max(abs(pz - c["z"]) - size["z"] / 2.0, 0.0)
                d["distance"] = round(math.hypot(dx, dz), 4)
                d["visible"] = entry["objectId"] in self._visible
                d["isInteractable"] = d["visible"]
                items.append(d)
            self._items = items
        return self._items

    @overload
    def __getitem__(self, i: int) -> dict[str, Any]: ...
    @overload
    def __getitem__(self, i: slice) -> list[dict[str, Any]]: ...
    def __getitem__(self, i):  # type: ignore[no-untyped-def]
        return self._list()[i]

    def __len__(self) -> int:
        return len(self._static)

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(self._list())

    def __repr__(self) -> str:
        return f"<{len(self)} objects>"


class HouseEnv:
    """The embedded, pure Python/numba household simulator."""

    def __init__(
        self,
        width: int = 224,
        height: int = 224,
        hfov_deg: float = 90.0,
        camera_height: float = CAMERA_HEIGHT,
        visibility_distance: float = VISIBILITY_DISTANCE,
        catalog: Catalog | None = None,
    ) -> None:
        if not 1.5 <= camera_height <= 1.6:
            raise InvalidArgumentError(f"camera_height {camera_height} m is outside 1.5-1.6 m")
        self.renderer = BoxRenderer(width, height, hfov_deg)
        self.intrinsics = CameraIntrinsics.from_fov(width, height, hfov_deg, camera_height)
        self.camera_height = camera_height
        self.visibility_distance = visibility_distance
        self.catalog = catalog or default_catalog()
        self._house: House | None = None
        self._world: World | None = None
        self.pose = Pose(0.0, 0.0)
        self.step_count = 0
        self._reachable: set[tuple[float, float]] = set()
        self._arrays: SceneArrays = SceneArrays.empty()
        self._arrays_version = -1
        self._frame: Frame | None = None
        self._present: dict[int, str] = {}
        self._id_to_object: dict[int, str] = {}
        self._static_meta: tuple[int, list[dict[str, Any]]] | None = None

    # ------------------------------------------------------------ properties
    @property
    def house(self) -> House:
        if self._house is None:
            raise InvalidStateError("no scene loaded", hint="call env.reset(house) first")
        return self._house

    @property
    def world(self) -> World:
        """Ground truth. Only the evaluator and the named oracle ablations may read this."""
        if self._world is None:
            raise InvalidStateError("no scene loaded", hint="call env.reset(house) first")
        return self._world

    # ------------------------------------------------------------------ API
    def reset(self, scene: House | dict[str, Any] | int | None = None, pose: Pose | None = None) -> Observation:
        """Load a house (a :class:`House`, its ``to_dict()``, or a procedural seed)."""
        if scene is None:
            scene = 0
        if isinstance(scene, bool):
            raise InvalidArgumentError("scene must be a House, a house dict or an integer seed")
        if isinstance(scene, int):
            from eif_agent.envs.house.procedural import generate_house

            scene = generate_house(scene)
        elif isinstance(scene, dict):
            scene = House.from_dict(scene)
        if not isinstance(scene, House):
            raise InvalidArgumentError(
                f"cannot load a scene of type {type(scene).__name__}",
                hint="pass a House, House.to_dict(), or an integer procedural seed",
            )
        self._house = scene
        self._world = World(scene, self.catalog)
        self._reachable = {(round(x, 2), round(z, 2)) for x, z in scene.reachable}
        self.step_count = 0
        start = pose or scene.start
        if (round(start.x, 2), round(start.z, 2)) not in self._reachable:
            raise InvalidArgumentError(f"start pose ({start.x}, {start.z}) is not a reachable position")
        self.pose = start
        self._static_meta = None
        self._arrays_version = -1
        return self._observe("Initialize", True, "")

    def step(self, action: str, **args: Any) -> Observation:
        validate_action(action, args)
        self.house  # noqa: B018 - raises if no scene is loaded
        self.step_count += 1
        error, action_return = self._dispatch(action, args)
        return self._observe(action, error is None, error or "", action_return)

    def get_state(self) -> dict[str, Any]:
        """The whole episode as JSON-safe data; ``set_state`` restores it exactly."""
        return {
            "format": STATE_FORMAT,
            "house": self.house.to_dict(),
            "world": self.world.to_dict(),
            "pose": self.pose.to_dict(),
            "step_count": self.step_count,
        }

    def set_state(self, state: dict[str, Any]) -> Observation:
        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise InvalidStateError(
                f"not an embedded-house state (format {state.get('format') if isinstance(state, dict) else None!r})",
                hint=f"pass a dict from HouseEnv.get_state() with format {STATE_FORMAT!r}",
            )
        try:
            house = House.from_dict(state["house"])
            self.reset(house, Pose.from_dict(state["pose"]))
            self.world.load_dict(state["world"])
            self.step_count = int(state["step_count"])
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidStateError(f"corrupt state: {exc!r}") from exc
        return self._observe("SetState", True, "")

    # -------------------------------------------------------------- actions
    def _dispatch(self, action: str, args: dict[str, Any]) -> tuple[str | None, Any]:
        if action in ("MoveAhead", "MoveBack", "MoveLeft", "MoveRight"):
            return self._move(action, float(args.get("moveMagnitude", GRID_SIZE))), None
        if action in ("RotateLeft", "RotateRight"):
            degrees = float(args.get("degrees", 90.0))
            if degrees % 90 != 0:
                raise InvalidArgumentError(f"{action}: degrees must be a multiple of 90 on the grid, got {degrees}")
            sign = -1.0 if action == "RotateLeft" else 1.0
            self.pose = Pose(self.pose.x, self.pose.z, (self.pose.yaw + sign * degrees) % 360.0, self.pose.horizon)
            return None, None
        if action in ("LookUp", "LookDown"):
            degrees = float(args.get("degrees", 30.0))
            horizon = self.pose.horizon + (-degrees if action == "LookUp" else degrees)
            lo, hi = HORIZON_LIMITS
            if not lo - 1e-6 <= horizon <= hi + 1e-6:
                way = "up" if action == "LookUp" else "down"
                return f"can't look {way} beyond {abs(lo if way == 'up' else hi):g} degrees {'above' if way == 'up' else 'below'} the forward horizon", None
            self.pose = Pose(self.pose.x, self.pose.z, self.pose.yaw, horizon)
            return None, None
        if action in ("Teleport", "TeleportFull"):
            return self._teleport(args), None
        if action == "GetReachablePositions":
            return None, [{"x": x, "y": AGENT_Y, "z": z} for x, z in self.house.reachable]
        if action in ("Pass", "Done"):
            return None, None
        if action in INTERACTION_ACTIONS:
            return self._interact(action, args), None
        raise AssertionError(f"unhandled action {action}")  # pragma: no cover - ACTIONS is closed

    def _move(self, action: str, magnitude: float) -> str | None:
        steps = magnitude / GRID_SIZE
        if magnitude <= 0 or abs(steps - round(steps)) > 1e-6:
            raise InvalidArgumentError(f"{action}: moveMagnitude must be a positive multiple of {GRID_SIZE} m")
        fx, fz = self.pose.forward()
        direction = {"MoveAhead": (fx, fz), "MoveBack": (-fx, -fz), "MoveRight": (fz, -fx), "MoveLeft": (-fz, fx)}[action]
        x, z = self.pose.x, self.pose.z
        for _ in range(int(round(steps))):
            nx, nz = snap(x + direction[0] * GRID_SIZE), snap(z + direction[1] * GRID_SIZE)
            if (nx, nz) not in self._reachable:
                name = blocker_name(list(self.world.objects.values()), nx, nz)
                return f"{name} is blocking Agent 0 from moving 0"
            x, z = nx, nz
        self.pose = Pose(x, z, self.pose.yaw, self.pose.horizon)
        return None

    def _teleport(self, args: dict[str, Any]) -> str | None:
        pos = args.get("position", {"x": self.pose.x, "z": self.pose.z})
        rot = args.get("rotation", self.pose.yaw)
        horizon = args.get("horizon", self.pose.horizon)
        try:
            x, z = float(pos["x"]), float(pos["z"])
            yaw = float(rot["y"]) if isinstance(rot, dict) else float(rot)
            horizon = float(horizon)
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidArgumentError(
                f"Teleport: malformed arguments ({exc!r})",
                hint="position={'x': .., 'y': .., 'z': ..}, rotation=<deg> or {'y': <deg>}, horizon=<deg>",
            ) from exc
        if yaw % 90 != 0:
            raise InvalidArgumentError(f"Teleport: rotation must be a multiple of 90 on the grid, got {yaw}")
        lo, hi = HORIZON_LIMITS
        if not lo <= horizon <= hi:
            return f"Teleport: horizon {horizon:g} is outside [{lo:g}, {hi:g}]"
        if (snap(x), snap(z)) not in self._reachable or abs(snap(x) - x) > 1e-3 or abs(snap(z) - z) > 1e-3:
            return f"Teleport: ({x:.2f}, {z:.2f}) is not a reachable position"
        self.pose = Pose(snap(x), snap(z), yaw % 360.0, horizon)
        return None

    def _interact(self, action: str, args: dict[str, Any]) -> str | None:
        world = self.world
        oid = args["objectId"]
        obj = world.objects.get(oid)
        if obj is None or obj.removed:
            return f"Object ID appears to be invalid: {oid!r}"
        if action == "PutObject" and world.held is None:
            return "Nothing is in the agent's hand to put down"
        if world.in_hand_or_carried(oid) and action != "SliceObject":
            return f"{oid} is in the agent's hand"
        reach_error = self._reach_error(oid)
        if reach_error:
            return reach_error
        if action == "PickupObject":
            return interactions.pickup(world, oid)
        if action == "PutObject":
            force = bool(args.get("forceAction", False))
            return interactions.put(world, oid, (self.pose.x, self.pose.z), force=force)
        if action == "OpenObject":
            return interactions.open_object(world, oid)
        if action == "CloseObject":
            return interactions.close_object(world, oid)
        if action in ("ToggleObjectOn", "ToggleObjectOff"):
            return interactions.toggle(world, oid, on=action == "ToggleObjectOn")
        return interactions.slice_object(world, oid)

    def _reach_error(self, oid: str) -> str | None:
        if oid not in self._present.values():
            return f"{oid} is not interactable and (perhaps it is occluded by something)."
        dist = self.world.objects[oid].distance_xz(self.pose.x, self.pose.z)
        if dist > self.visibility_distance + 1e-6:
            return f"{oid} is not interactable: it is {dist:.2f} m away (visibilityDistance is {self.visibility_distance:g} m)"
        return None

    # ---------------------------------------------------------- observation
    def _render(self) -> Frame:
        world = self.world
        if self._arrays_version != world.version:
            self._arrays = build_scene_arrays(world)
            self._arrays_version = world.version
            self._id_to_object = {iid: oid for oid, iid in world.instance_ids.items()}
        frame = self.renderer.render(
            self._arrays, self.pose.x, self.camera_height, self.pose.z, self.pose.yaw, self.pose.horizon
        )
        counts = np.bincount(frame.instance.ravel(), minlength=1)
        present = np.flatnonzero(counts)
        self._present = {int(i): self._id_to_object[int(i)] for i in present if i != 0}
        self._frame = frame
        return frame

    def _observe(self, action: str, success: bool, error: str, action_return: Any = None) -> Observation:
        frame = self._render()
        world = self.world
        visible = frozenset(
            oid
            for oid in self._present.values()
            if world.objects[oid].distance_xz(self.pose.x, self.pose.z) <= self.visibility_distance + 1e-6
        )
        inventory = (
            [{"objectId": world.held, "objectType": world.objects[world.held].object_type}] if world.held else []
        )
        return Observation(
            rgb=frame.rgb,
            depth=frame.depth,
            instance=frame.instance,
            segments=dict(self._present),
            pose=self.pose,
            intrinsics=self.intrinsics,
            last_action=action,
            last_action_success=success,
            error_message=error,
            inventory=inventory,
            objects=_ObjectMetadata(self._static_metadata(), visible, self.pose),  # type: ignore[arg-type]
            action_return=action_return,
            step_count=self.step_count,
        )

    def _static_metadata(self) -> list[dict[str, Any]]:
        """The state-dependent metadata, rebuilt only when the world changed."""
        world = self.world
        if self._static_meta is None or self._static_meta[0] != world.version:
            self._static_meta = (world.version, [self._static_entry(o) for o in world.objects.values()])
        return self._static_meta[1]

    def _static_entry(self, obj: Any) -> dict[str, Any]:
        world = self.world
        spec = world.spec(obj)
        children = world.children(obj.object_id)
        return {
            "objectId": obj.object_id,
            "objectType": obj.object_type,
            "name": obj.object_id,
            "position": {"x": obj.x, "y": round(obj.y + obj.size_y / 2, 4), "z": obj.z},
            "rotation": {"x": 0.0, "y": obj.facing, "z": 0.0},
            "axisAlignedBoundingBox": {
                "center": {"x": obj.x, "y": round(obj.y + obj.size_y / 2, 4), "z": obj.z},
                "size": {"x": obj.size_x, "y": obj.size_y, "z": obj.size_z},
            },
            "receptacle": spec.receptacle,
            "receptacleObjectIds": list(children) if spec.receptacle and children else None,
            "parentReceptacles": [obj.parent_id] if obj.parent_id else None,
            "pickupable": spec.pickupable,
            "isPickedUp": obj.is_picked_up,
            "moveable": spec.moveable,
            "openable": spec.openable,
            "isOpen": obj.is_open,
            "openness": 1.0 if obj.is_open else 0.0,
            "toggleable": spec.toggleable,
            "isToggled": obj.is_toggled,
            "breakable": spec.breakable,
            "isBroken": obj.is_broken,
            "sliceable": spec.sliceable,
            "isSliced": obj.is_sliced,
            "cookable": spec.cookable,
            "isCooked": obj.is_cooked,
            "dirtyable": spec.dirtyable,
            "isDirty": obj.is_dirty,
            "canFillWithLiquid": spec.can_fill,
            "isFilledWithLiquid": obj.is_filled,
            "fillLiquid": "water" if obj.is_filled else None,
            "canBeUsedUp": spec.used_up,
            "isUsedUp": obj.is_used_up,
            "isHeatSource": spec.heat_source,
            "isColdSource": spec.cold_source,
            "temperature": obj.temperature,
            "roomId": obj.room_id,
            "removed": obj.removed,
        }


__all__ = ["ACTIONS", "CAMERA_HEIGHT", "VISIBILITY_DISTANCE", "HouseEnv"]
