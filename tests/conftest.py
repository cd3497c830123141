"""Shared fixtures: feature schemas used across the GP tests."""

import random

import pytest
import torch

# small models: one thread is fastest and keeps parallel test processes from oversubscribing the cores
torch.set_num_threads(1)

MIXED = {"x_velocity": float, "ctrl_0": float, "ctrl_1": float, "is_healthy": bool, "done_flag": bool}
FLOAT_ONLY = {"a": float, "b": float, "c": float}
SINGLE = {"x": float}
SINGLE_BOOL = {"flag": bool}

SCHEMAS = {"mixed": MIXED, "float_only": FLOAT_ONLY, "single": SINGLE, "single_bool": SINGLE_BOOL}


@pytest.fixture(autouse=True)
def _seed_random():
    random.seed(1234)
