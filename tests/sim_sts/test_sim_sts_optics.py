"""The twin's named STS optics presets: "real-matched", the twin's default, sees the real
sensor's dot grid and moves it less; "narrow" is the twin's former optics, bit for bit."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from contact_bench import ContactBench

from sim.configs import ConfigError
from sim.start_pose import Q_SEED
from sim.sts.config import (
    DEFAULT_STS_OPTICS,
    MEMBRANE_POISSON,
    MEMBRANE_SHEAR_MODULUS,
    STS_OPTICS,
    STS_OPTICS_ENV,
    StsSimConfig,
    recorded_sts_optics,
    sts_optics_config,
)
from sim.sts.simulator import StsSimulator
from sim.twin import TwinConfig
from studio.cli import _set_sts_optics, main

#: The optics as main had them before the presets existed; the class's defaults (the
#: "narrow" preset) must keep every one of them (so its frames stay bit-identical).
TODAY = {
    "dot_cols": 20,
    "dot_rows": 10,
    "dot_pitch_px": 9.8,
    "dot_radius_px": 3.0,
    "camera_fovy_deg": None,  # the XML camera's 36 deg
    "ray_cols": 36,
    "ray_rows": 20,
    "rays_on_membrane_only": False,
    "shear_stiffness": None,  # the pad joints' springs
    "twist_stiffness": None,
    "membrane_shear_modulus": None,  # so fixed, not by footprint
    "tactile_scene_blur_px": 0.0,
}
#: px, the real sensor's dot pitch (DESIGN.md section 4), +-20 %
REAL_PITCH = (0.8 * 7.0, 1.2 * 7.7)


def test_the_twin_defaults_to_real_matched_and_narrow_is_the_former_optics(monkeypatch):
    monkeypatch.delenv(STS_OPTICS_ENV, raising=False)
    narrow = StsSimConfig()
    assert {k: getattr(narrow, k) for k in TODAY} == TODAY
    assert STS_OPTICS["narrow"]() == narrow == sts_optics_config("narrow")
    assert TwinConfig().sts_optics_name() == DEFAULT_STS_OPTICS == "real-matched"


def test_the_former_name_of_the_narrow_optics_says_what_it_is_now(monkeypatch):
    with pytest.raises(ConfigError, match="'default' is now called 'narrow'"):
        sts_optics_config("default")
    monkeypatch.setenv(STS_OPTICS_ENV, "default")
    with pytest.raises(ConfigError, match="valid presets: real-matched, narrow"):
        TwinConfig().sts_optics_name()
    # an experiment run recorded before the rename means the narrow optics by it
    assert recorded_sts_optics("default") == "narrow"
    assert recorded_sts_optics("real-matched") == "real-matched"


def test_the_preset_carries_every_optics_change():
    c = StsSimConfig.matched_to_real(seed=5)
    assert (c.dot_cols * c.dot_rows, c.dot_pitch_px, c.dot_radius_px) == (150, 8.6, 2.7)
    assert (c.ray_cols, c.ray_rows, c.camera_fovy_deg) == (48, 28, 53.0)
    assert c.rays_on_membrane_only and c.tactile_scene_blur_px == 4.0
    # the stuck patch's stiffness follows the footprint, from the gel's shear modulus
    assert (c.shear_stiffness, c.twist_stiffness) == (None, None)
    assert c.membrane_shear_modulus == MEMBRANE_SHEAR_MODULUS
    assert c.seed == 5 and sts_optics_config("real-matched", seed=5) == c
    # nothing else differs from the default (the mechanics stay as they are)
    changed = {
        f.name
        for f in dataclasses.fields(StsSimConfig)
        if getattr(c, f.name) != getattr(StsSimConfig(seed=5), f.name)
    }
    # 10 rows in both; the patch's floor is the pad joints' springs in both
    assert changed == set(TODAY) - {"dot_rows", "shear_stiffness", "twist_stiffness"}


def test_an_unknown_preset_lists_the_valid_ones(monkeypatch):
    for build in (lambda: sts_optics_config("bogus"), lambda: TwinConfig(sts_optics="bogus")):
        with pytest.raises(ConfigError, match="valid presets: real-matched, narrow"):
            build()
    monkeypatch.setenv(STS_OPTICS_ENV, "bogus")
    with pytest.raises(ConfigError, match="valid presets: real-matched, narrow"):
        TwinConfig().sts_optics_name()


def test_the_command_line_option_names_the_twins_preset(monkeypatch, capsys):
    monkeypatch.delenv(STS_OPTICS_ENV, raising=False)
    with pytest.raises(SystemExit) as exc:
        main(["replay", "--sts-optics", "bogus"])
    assert exc.value.code == 2
    assert "valid presets: real-matched, narrow" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["experiment", "replay-fm", "--sts-optics", "real-matched", "--help"])
    assert "--sts-optics" in capsys.readouterr().out
    monkeypatch.setenv(STS_OPTICS_ENV, "real-matched")  # restored after the test
    _set_sts_optics("narrow")
    assert TwinConfig().sts_optics_name() == "narrow"
    assert TwinConfig(sts_optics="real-matched").sts_optics_name() == "real-matched"


def test_the_twins_narrow_sensor_draws_the_former_frames(sphere_bench, monkeypatch):
    """The twin's sensor under the narrow preset, built through the preset registry,
    draws the same frames as a sensor with the former values set explicitly, and leaves
    the XML camera alone."""
    monkeypatch.setenv(STS_OPTICS_ENV, "narrow")
    twin = sphere_bench.twin
    twin.reset_to_joints(Q_SEED)
    sphere_bench.move_to(np.array([0.0, 0.0, 0.008, 0.0, 0.0, 0.0]))
    sphere_bench.step(6)
    twin._sts = None  # built anew from the twin's (narrow) config
    explicit = StsSimulator(
        sphere_bench.model,
        twin.renderer,
        StsSimConfig(**TODAY),  # type: ignore[arg-type]
    )
    twins = twin.sts  # reset from the twin's episode seed
    explicit.reset(twin._episode_seed)
    cam = mujoco.mj_name2id(sphere_bench.model, mujoco.mjtObj.mjOBJ_CAMERA, "sts_camera")
    assert sphere_bench.model.cam_fovy[cam] == 36.0
    for _ in range(3):
        sphere_bench.step()
        a = twins.render(sphere_bench.data, "tactile")
        b = explicit.render(sphere_bench.data, "tactile")
        assert np.array_equal(a, b)
    twin._sts = None


@pytest.fixture(scope="module")
def matched_bench():
    """A bench of its own: the preset sets the compiled model's camera field of view."""
    bench = ContactBench("sphere")
    yield bench
    bench.twin.close()


def _press_and_shear(p):
    p.frames(3)
    rest = p.reading
    p.press(0.010)
    p.go(np.array([0.003, 0.0, 0.010, 0.0, 0.0, 0.0]), steps=3)
    return rest, p.reading


def test_the_preset_sees_the_real_grid_and_moves_it_less(press, matched_bench):
    bench = matched_bench
    bench.twin.reset_to_joints(Q_SEED)
    bench.move_to(np.zeros(6))
    sensor = StsSimulator(bench.model, bench.twin.renderer, StsSimConfig.matched_to_real(seed=3))
    cam = mujoco.mj_name2id(bench.model, mujoco.mjtObj.mjOBJ_CAMERA, "sts_camera")
    assert bench.model.cam_fovy[cam] == 53.0
    rest, pressed = _press_and_shear(type(press)(bench, sensor))
    assert 140 <= rest.n_markers <= 160
    assert REAL_PITCH[0] <= rest.pitch_px <= REAL_PITCH[1]
    _, pressed_default = _press_and_shear(press)
    matched, default = pressed.deformation, pressed_default.deformation
    assert matched is not None and default is not None
    assert 0 < matched.disp_p95_px < default.disp_p95_px
    assert matched.disp_p95_pitch < default.disp_p95_pitch


def _disc(model, radius_m):
    return np.linalg.norm(model.cells[:, :2], axis=1) <= radius_m


def test_a_wider_contact_shears_the_membrane_less_per_newton(matched_bench):
    """With the gel's shear modulus the stuck patch is Mindlin's bonded disc: its shear
    stiffness grows with the footprint's radius and its twist stiffness with the cube, so
    the same pull moves the dots of a wide contact less; never softer than the whole pad
    (the camera sees at most the pad's travel)."""
    sensor = StsSimulator(matched_bench.model, None, StsSimConfig.matched_to_real(seed=3))
    model = sensor.deformation_model
    centre = np.zeros(2)
    k5, t5 = model.patch_stiffness(_disc(model, 0.005), centre)
    k10, t10 = model.patch_stiffness(_disc(model, 0.010), centre)
    _, t12 = model.patch_stiffness(_disc(model, 0.012), centre)
    mindlin = 8 * MEMBRANE_SHEAR_MODULUS * 0.005 / (2 - MEMBRANE_POISSON)
    assert k5 == pytest.approx(mindlin, rel=0.1)
    assert k10 / k5 == pytest.approx(2.0, rel=0.1)
    assert t10 == pytest.approx(16 * MEMBRANE_SHEAR_MODULUS * 0.010**3 / 3, rel=0.15)
    assert t12 / t10 == pytest.approx(1.2**3, rel=0.15)
    assert t5 == model.stiffness[1]  # a 5 mm disc twists softer than the whole pad would
    one_cell = np.zeros(len(model.cells), bool)
    one_cell[np.argmin(np.linalg.norm(model.cells[:, :2], axis=1))] = True
    pad = model.stiffness
    assert model.patch_stiffness(one_cell, centre) == pad  # floored at the pad's springs
    narrow = StsSimulator(matched_bench.model, None, StsSimConfig(seed=3)).deformation_model
    assert narrow.patch_stiffness(_disc(narrow, 0.010), centre) == narrow.stiffness  # fixed


def test_the_patch_stiffness_is_set_one_way_only():
    with pytest.raises(ConfigError, match="either membrane_shear_modulus"):
        StsSimConfig(membrane_shear_modulus=1e5, shear_stiffness=4000.0)
    with pytest.raises(ConfigError, match="membrane_shear_modulus must be > 0"):
        StsSimConfig(membrane_shear_modulus=0.0)
