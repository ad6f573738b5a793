"""Shared fixtures: the paper's helix (a = 1, b = 0.1) and its closed-form frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pathctl.paths import Helix

A, B = 1.0, 0.1


@pytest.fixture
def helix() -> Helix:
    return Helix(A, B)


def helix_closed_form(s: np.ndarray, a: float = A, b: float = B) -> dict[str, np.ndarray]:
    """T, N, B, κ, τ of the helix of eq. (57), derived by hand from r(s)."""
    c = np.hypot(a, b)
    phi = s / c
    z = np.zeros_like(s)
    t = np.stack([-a / c * np.sin(phi), a / c * np.cos(phi), z + b / c], axis=-1)
    n = np.stack([-np.cos(phi), -np.sin(phi), z], axis=-1)
    bn = np.stack([b / c * np.sin(phi), -b / c * np.cos(phi), z + a / c], axis=-1)
    return {"T": t, "N": n, "B": bn, "kappa": a / c**2, "tau": b / c**2}


DATA = Path(__file__).resolve().parent / "data"
#: A hand-written four-joint arm (yaw + three pitch joints, 0.9 m from the shoulder at z = 0.4 m).
ARM4 = DATA / "arm4.urdf"


@pytest.fixture
def arm4():
    from pathctl.robot import Robot

    return Robot.from_urdf(ARM4, "tip")
