"""Run the executable Env contract on every backend that is installed."""

from __future__ import annotations

import importlib.util

import pytest

from eif_agent.envs.checker import EnvContractError, check_env, check_observation
from eif_agent.envs.house.env import HouseEnv

from .conftest import make_kitchen

BACKENDS = ["embedded"] + (["thor"] if importlib.util.find_spec("ai2thor") else [])


@pytest.mark.parametrize("backend", BACKENDS)
def test_check_env(backend: str) -> None:
    if backend == "thor":
        pytest.skip("the AI2-THOR backend is a later issue; ai2thor is installed but no backend exists yet")
    check_env(HouseEnv(width=64, height=64), make_kitchen())


def test_checker_catches_a_broken_observation() -> None:
    env = HouseEnv(width=32, height=32)
    obs = env.reset(make_kitchen())
    obs.segments = {}
    with pytest.raises(EnvContractError, match="segments"):
        check_observation(obs)
