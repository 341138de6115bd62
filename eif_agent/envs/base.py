"""The environment contract every backend implements (embedded house, AI2-THOR).

The shape follows AI2-THOR so that agent code written against the embedded
simulator runs unchanged on ProcTHOR: the same action names, the same
metadata fields, the same *failure* behaviour (a failed action returns
``last_action_success=False`` and an ``error_message``; it never raises).
Only programming mistakes raise: an unknown action name
(:class:`~eif_agent.errors.InvalidActionError`) or malformed arguments
(:class:`~eif_agent.errors.InvalidArgumentError`).

Coordinates are AI2-THOR's: metres, ``y`` up, ``x`` and ``z`` on the floor.
``yaw`` 0 faces +z and 90 faces +x (RotateRight adds 90). ``horizon`` is the
camera pitch in degrees, positive looking *down*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from eif_agent.errors import InvalidActionError, InvalidArgumentError

#: Action name -> (required argument names, optional argument names).
ACTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "MoveAhead": ((), ("moveMagnitude",)),
    "MoveBack": ((), ("moveMagnitude",)),
    "MoveLeft": ((), ("moveMagnitude",)),
    "MoveRight": ((), ("moveMagnitude",)),
    "RotateLeft": ((), ("degrees",)),
    "RotateRight": ((), ("degrees",)),
    "LookUp": ((), ("degrees",)),
    "LookDown": ((), ("degrees",)),
    "Teleport": ((), ("position", "rotation", "horizon")),
    "TeleportFull": ((), ("position", "rotation", "horizon", "standing")),
    "GetReachablePositions": ((), ()),
    "PickupObject": (("objectId",), ("forceAction",)),
    "PutObject": (("objectId",), ("forceAction", "placeStationary")),
    "OpenObject": (("objectId",), ("openness", "forceAction", "moveMagnitude")),
    "CloseObject": (("objectId",), ("forceAction",)),
    "ToggleObjectOn": (("objectId",), ("forceAction",)),
    "ToggleObjectOff": (("objectId",), ("forceAction",)),
    "SliceObject": (("objectId",), ("forceAction",)),
    "Pass": ((), ()),
    "Done": ((), ()),
}

#: Actions that change only the agent's pose or nothing at all.
NAVIGATION_ACTIONS = frozenset(
    {"MoveAhead", "MoveBack", "MoveLeft", "MoveRight", "RotateLeft", "RotateRight", "LookUp", "LookDown"}
)
INTERACTION_ACTIONS = frozenset(
    {
        "PickupObject",
        "PutObject",
        "OpenObject",
        "CloseObject",
        "ToggleObjectOn",
        "ToggleObjectOff",
        "SliceObject",
    }
)


def validate_action(action: str, args: dict[str, Any]) -> None:
    """Raise a typed error for a programming mistake in an action call."""
    if action not in ACTIONS:
        close = [name for name in ACTIONS if name.lower() == str(action).lower()]
        hint = f"did you mean {close[0]!r}?" if close else f"known actions: {', '.join(ACTIONS)}"
        raise InvalidActionError(f"unknown action {action!r}", hint=hint)
    required, optional = ACTIONS[action]
    missing = [name for name in required if name not in args]
    if missing:
        raise InvalidArgumentError(
            f"{action} needs argument(s) {', '.join(missing)}",
            hint=f"call step({action!r}, {missing[0]}=...)",
        )
    extra = [name for name in args if name not in required and name not in optional]
    if extra:
        raise InvalidArgumentError(
            f"{action} does not take argument(s) {', '.join(extra)}",
            hint=f"{action} takes {', '.join(required + optional) or 'no arguments'}",
        )
    if "objectId" in args and not isinstance(args["objectId"], str):
        raise InvalidArgumentError(
            f"{action}: objectId must be a string, got {type(args['objectId']).__name__}"
        )
    for name in ("moveMagnitude", "degrees", "horizon", "openness"):
        if name in args and not isinstance(args[name], (int, float)):
            raise InvalidArgumentError(f"{action}: {name} must be a number")


@dataclass(frozen=True)
class Pose:
    """Agent pose on the floor plus camera pitch.

    ``yaw`` is in degrees (0 faces +z, 90 faces +x); ``horizon`` is the camera
    pitch in degrees, positive looking down, as AI2-THOR's ``cameraHorizon``.
    """

    x: float
    z: float
    yaw: float = 0.0
    horizon: float = 0.0

    def forward(self) -> tuple[float, float]:
        """Unit vector (dx, dz) the agent faces."""
        rad = math.radians(self.yaw)
        return (math.sin(rad), math.cos(rad))

    def to_dict(self) -> dict[str, float]:
        return {"x": self.x, "z": self.z, "yaw": self.yaw, "horizon": self.horizon}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Pose:
        return cls(float(data["x"]), float(data["z"]), float(data.get("yaw", 0.0)), float(data.get("horizon", 0.0)))


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels; pixel (u, v) has its centre at (u+0.5, v+0.5).

    A point at camera coordinates (x right, y up, z forward) lands on
    ``u = cx + fx * x / z`` and ``v = cy - fy * y / z``; depth is the planar ``z``.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    camera_height: float

    @classmethod
    def from_fov(cls, width: int, height: int, hfov_deg: float, camera_height: float) -> CameraIntrinsics:
        f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        return cls(width, height, f, f, width / 2.0, height / 2.0, camera_height)

    @property
    def hfov_deg(self) -> float:
        return math.degrees(2.0 * math.atan(self.width / (2.0 * self.fx)))

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass
class Observation:
    """What one step returns.

    The agent may read ``rgb``, ``depth``, ``instance`` (standing in for a
    segmentation model), ``segments`` (instance id -> objectId/class for the
    ids in this frame, as a detector would give), ``pose``, ``intrinsics``,
    ``last_action_success``, ``error_message`` and ``inventory``.
    ``objects`` is AI2-THOR's full metadata: ground truth, for the evaluator
    and the named oracle ablations only.
    """

    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32, metres along the optical axis
    instance: np.ndarray  # (H, W) int32; 0 = floor, walls, ceiling
    segments: dict[int, str]  # instance id -> objectId, for ids present in `instance`
    pose: Pose
    intrinsics: CameraIntrinsics
    last_action: str
    last_action_success: bool
    error_message: str
    inventory: list[dict[str, str]] = field(default_factory=list)
    objects: list[dict[str, Any]] = field(default_factory=list)
    action_return: Any = None
    step_count: int = 0

    @property
    def metadata(self) -> dict[str, Any]:
        """An AI2-THOR-style ``event.metadata`` view of this observation."""
        return {
            "agent": {
                "position": {"x": self.pose.x, "y": 0.9, "z": self.pose.z},
                "rotation": {"x": 0.0, "y": self.pose.yaw, "z": 0.0},
                "cameraHorizon": self.pose.horizon,
                "isStanding": True,
            },
            "objects": self.objects,
            "inventoryObjects": self.inventory,
            "lastAction": self.last_action,
            "lastActionSuccess": self.last_action_success,
            "errorMessage": self.error_message,
            "actionReturn": self.action_return,
            "fov": self.intrinsics.hfov_deg,
            "screenWidth": self.intrinsics.width,
            "screenHeight": self.intrinsics.height,
        }

    @staticmethod
    def class_of(object_id: str) -> str:
        """The object type encoded in an objectId (``Apple|+01.00|...`` -> ``Apple``).

        Slices carry their own type in the last part (``...|AppleSliced_1``).
        """
        parts = object_id.split("|")
        last = parts[-1]
        if len(parts) > 1 and last and last[0].isalpha():
            return last.split("_")[0]
        return parts[0]


@runtime_checkable
class Env(Protocol):
    """An AI2-THOR-shaped environment.

    ``reset`` loads a scene and returns the first observation; ``step`` runs
    one action. Ordinary failures are reported in the observation; only
    programming mistakes raise.
    """

    def reset(self, scene: Any = None, pose: Pose | None = None) -> Observation: ...

    def step(self, action: str, **args: Any) -> Observation: ...

    def get_state(self) -> dict[str, Any]: ...

    def set_state(self, state: dict[str, Any]) -> Observation: ...
