"""Environments: the ``Env`` protocol and its backends.

This is the lowest layer: it knows nothing of maps, models or graphs.
"""

from eif_agent.envs.base import (
    ACTIONS,
    CameraIntrinsics,
    Env,
    Observation,
    Pose,
)

__all__ = ("ACTIONS", "CameraIntrinsics", "Env", "Observation", "Pose")
