"""An executable Env contract, in the spirit of Gymnasium's ``check_env``.

Every backend (the embedded house, the AI2-THOR backend when installed) must
pass ``check_env``; the test suite runs it on each. It checks what agent code
relies on: dtypes and shapes, the AI2-THOR metadata fields, that ordinary
failures are returned rather than raised while programming mistakes raise
typed errors, step determinism, and the state round trip.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from eif_agent.envs.base import Env, Observation
from eif_agent.errors import InvalidActionError

REQUIRED_OBJECT_FIELDS = (
    "objectId", "objectType", "visible", "position", "pickupable", "receptacle", "openable", "isOpen",
    "toggleable", "isToggled", "sliceable", "isSliced", "cookable", "isCooked", "dirtyable", "isDirty",
    "canFillWithLiquid", "isFilledWithLiquid", "parentReceptacles", "receptacleObjectIds", "isPickedUp",
)
PROBE_ACTIONS = ("RotateRight", "MoveAhead", "LookDown", "RotateLeft", "MoveAhead", "LookUp")


class EnvContractError(AssertionError):
    """The environment breaks the contract; the message says which clause."""


def _check(cond: bool, message: str) -> None:
    if not cond:
        raise EnvContractError(message)


def check_observation(obs: Observation) -> None:
    _check(isinstance(obs, Observation), f"step/reset must return an Observation, got {type(obs).__name__}")
    h, w = obs.intrinsics.height, obs.intrinsics.width
    _check(obs.rgb.shape == (h, w, 3) and obs.rgb.dtype == np.uint8, f"rgb must be ({h},{w},3) uint8")
    _check(obs.depth.shape == (h, w) and obs.depth.dtype == np.float32, f"depth must be ({h},{w}) float32")
    _check(obs.instance.shape == (h, w) and obs.instance.dtype == np.int32, f"instance must be ({h},{w}) int32")
    _check(bool(np.all(np.isfinite(obs.depth))) and float(obs.depth.min()) >= 0.0, "depth must be finite and >= 0")
    present = set(np.unique(obs.instance).tolist()) - {0}
    _check(present == set(obs.segments), "segments must list exactly the non-zero instance ids in the frame")
    _check(isinstance(obs.last_action_success, bool), "last_action_success must be a bool")
    _check(obs.last_action_success == (obs.error_message == ""), "error_message must be empty iff the action succeeded")
    objects = list(obs.objects)
    _check(len(objects) > 0, "objects metadata must not be empty")
    missing = [f for f in REQUIRED_OBJECT_FIELDS if f not in objects[0]]
    _check(not missing, f"object metadata lacks AI2-THOR fields {missing}")


def _fingerprint(obs: Observation) -> tuple[Any, ...]:
    return (obs.rgb.tobytes(), obs.depth.tobytes(), obs.instance.tobytes(), obs.pose, obs.error_message)


def check_env(env: Env, scene: Any) -> None:
    """Raise :class:`EnvContractError` naming the first broken clause."""
    obs = env.reset(scene)
    check_observation(obs)
    try:
        env.step("NotAnAction")
    except InvalidActionError:
        pass
    else:
        raise EnvContractError("an unknown action must raise InvalidActionError")
    failed = env.step("PickupObject", objectId="NoSuchObject|+00.00|+00.00|+00.00")
    check_observation(failed)
    _check(not failed.last_action_success and failed.error_message, "a bad objectId must be a returned failure")

    def run() -> list[tuple[Any, ...]]:
        out = [_fingerprint(env.reset(scene))]
        for action in PROBE_ACTIONS:
            o = env.step(action)
            check_observation(o)
            out.append(_fingerprint(o))
        return out

    _check(run() == run(), "the same actions from the same reset must give the same frames")
    env.reset(scene)
    env.step("RotateLeft")
    state = env.get_state()
    after = _fingerprint(env.step("MoveAhead"))
    env.set_state(state)
    _check(env.get_state() == state, "set_state(get_state()) must round-trip exactly")
    _check(_fingerprint(env.step("MoveAhead")) == after, "a restored state must continue identically")
