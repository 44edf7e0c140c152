"""Scenario fields added for the hard cases: velocity_field (radial), deposits, initial_damage."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError
from stability_helpers import hard, raw

from sphcore.particles import build_particles
from sphcore.runner import setup
from sphcore.schema import Scenario


def test_radial_velocity_field_points_at_the_centre():
    sc = hard("noh_implosion_2d")
    ps = build_particles(sc)
    r = np.sqrt((ps.x**2).sum(1))
    vr = (ps.v * ps.x).sum(1) / r
    np.testing.assert_allclose(vr, -1.0)
    np.testing.assert_allclose(np.sqrt((ps.v**2).sum(1)), 1.0)


def test_radial_velocity_field_centre_length_checked():
    d = raw("noh_implosion_2d")
    d["bodies"][0]["velocity_field"]["center"] = [0.0, 0.0, 0.0]
    with pytest.raises(ValidationError, match=r"bodies\[0\]\.velocity_field\.center"):
        Scenario.model_validate(d)


@pytest.mark.parametrize("profile", ["uniform", "kernel"])
def test_deposit_adds_exactly_its_energy(profile):
    d = raw("sedov_blast_2d")
    d["deposits"] = [{"center": [0.0, 0.0], "radius": 0.1, "energy": 2.5, "profile": profile}]
    sc = Scenario.model_validate(d)
    ps = build_particles(sc)
    added = np.sum(ps.m * (ps.e - 1e-5))
    assert added == pytest.approx(2.5, rel=1e-12)
    r = np.sqrt((ps.x**2).sum(1))
    assert np.all(ps.e[r >= 0.1] == 1e-5)
    inner = r < 0.1
    hot, rin = ps.e[inner] - 1e-5, r[inner]
    if profile == "uniform":
        np.testing.assert_allclose(hot, hot[0])
    else:
        assert hot[np.argmin(rin)] > 10 * hot[np.argmax(rin)]  # peaked at the centre, smooth to the edge


def test_deposit_centre_length_checked():
    d = raw("sedov_blast_2d")
    d["deposits"][0]["center"] = [0.0]
    with pytest.raises(ValidationError, match=r"deposits\[0\]\.center"):
        Scenario.model_validate(d)


@pytest.mark.parametrize("D", [1.0, 0.5])
def test_initial_damage_is_stored_as_root_and_kept_by_the_cap(D):
    d = raw("damaged_column_2d")
    d["bodies"][0]["initial_damage"] = D
    sim = setup(Scenario.model_validate(d))
    a = sim.arrays
    np.testing.assert_allclose(a["dmg"], D ** 0.5)
    assert np.all(a["n_flaws"] > 0)
    np.testing.assert_array_equal(a["n_act"], np.ceil(D * a["n_flaws"] - 1e-9).astype(int))
    sim.evaluate()
    sim.advance(5, 1.0)
    assert np.all(sim.field("damage") >= D - 1e-12)
    if D == 1.0:
        assert np.all(sim.field("damage") == 1.0)


def test_initial_damage_bounds():
    d = raw("damaged_column_2d")
    d["bodies"][0]["initial_damage"] = 1.5
    with pytest.raises(ValidationError, match="initial_damage"):
        Scenario.model_validate(d)
