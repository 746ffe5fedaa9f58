"""Shared fixtures: the packaged parameters and the arm model, built once per session."""

from __future__ import annotations

import pytest

from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.parameters import ModelParameters, load_parameters


@pytest.fixture(scope="session")
def params() -> ModelParameters:
    return load_parameters()


@pytest.fixture(scope="session")
def arm(params: ModelParameters) -> ArmModel:
    return ArmModel(params)
