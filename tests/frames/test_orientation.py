"""Quaternions along s (Section 5.4): conversion, sign continuity, trajectory lengths."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pathctl.frames import FRAME_VARIANTS, make_frame
from pathctl.frames.orientation import (
    frame_quaternions,
    make_continuous,
    quaternion_to_rotation,
    rotation_to_quaternion,
    trajectory_length,
)


def test_rotation_to_quaternion_against_scipy():
    rots = Rotation.random(500, random_state=3)
    q = rotation_to_quaternion(rots.as_matrix())
    ref = rots.as_quat(scalar_first=True)
    # Same rotation: q = ±ref.
    assert np.abs(np.abs(np.einsum("ij,ij->i", q, ref)) - 1.0).max() < 1e-12
    np.testing.assert_allclose(quaternion_to_rotation(q), rots.as_matrix(), atol=1e-12)
    # Rotations by 180 degrees (w = 0) are the hard case for the trace formula.
    flips = Rotation.from_rotvec(np.pi * np.eye(3)).as_matrix()
    np.testing.assert_allclose(
        quaternion_to_rotation(rotation_to_quaternion(flips)), flips, atol=1e-12
    )


def test_make_continuous_removes_sign_jumps():
    angles = np.linspace(0.0, 6 * np.pi, 2000)
    q = rotation_to_quaternion(Rotation.from_rotvec(angles[:, None] * [0, 0, 1]).as_matrix())
    c = make_continuous(q)
    assert np.linalg.norm(np.diff(c, axis=0), axis=1).max() < 1e-2
    assert np.linalg.norm(np.diff(q, axis=0), axis=1).max() > 1.0  # the raw ones jump


@pytest.mark.parametrize("variant", FRAME_VARIANTS)
def test_quaternion_length_on_helix_closed_form(helix, variant):
    """A frame turning at |ω| rad/m traces S^3 at |ω|/2 per metre.

    Serret–Frenet: ω = τ T + κ B, |ω| = 1/c; Bishop: ω = T x dT/ds, |ω| = κ = a/c².
    """
    s = np.linspace(0.0, 30.0, 30001)
    q = frame_quaternions(make_frame(variant, helix, span=(0.0, 30.0)), s)
    expected = 30.0 / (2 * helix.c) if variant == "serret-frenet" else 30.0 * helix.kappa / 2
    assert abs(trajectory_length(q) - expected) < 1e-6
    assert np.abs(np.linalg.norm(q, axis=1) - 1.0).max() < 1e-12


def test_bishop_rotates_less_than_serret_frenet(helix):
    s = np.linspace(0.0, 30.0, 3001)
    lengths = {
        v: trajectory_length(frame_quaternions(make_frame(v, helix, span=(0.0, 30.0)), s))
        for v in FRAME_VARIANTS
    }
    assert lengths["serret-frenet"] > lengths["bishop-sf-init"]
    assert math.isclose(lengths["bishop-sf-init"], lengths["bishop-arbitrary"], rel_tol=1e-9)
    assert math.isclose(lengths["bishop-sf-init"], lengths["bishop-from-sf"], rel_tol=1e-9)
