"""StsConfig: the per-sensor settings stored with data."""

from __future__ import annotations

import numpy as np
import pytest

from backend.sts.config import PRESETS, StsConfig, preset
from sim.configs import ConfigError


def test_defaults_are_the_design_numbers():
    cfg = StsConfig()
    assert cfg.size == (212, 120)
    assert (cfg.threshold_block, cfg.threshold_c, cfg.border_px) == (25, 2.0, 10)
    assert (cfg.reference_match_px, cfg.deadband_px, cfg.track_radius_px) == (7.0, 10.0, 5.0)
    assert (cfg.neighbours, cfg.outlier_std, cfg.lowpass_new) == (8, 2.0, 0.7)
    assert (cfg.contact_on_px, cfg.contact_off_px, cfg.contact_frames) == (0.7, 0.25, 4)


def test_json_round_trip_keeps_every_field_including_the_homography():
    h = np.array([[1.01, 0.02, -3.0], [0.0, 0.99, 1.5], [1e-5, 0.0, 1.0]])
    cfg = StsConfig(name="real", image_width=160, homography=h, deadband_px=8.0)
    back = StsConfig.from_json(cfg.to_json())
    assert back == cfg
    assert np.allclose(np.array(back.homography), h)
    mean_only = StsConfig(contact_patch_on_px=None)  # the mean-displacement flag alone
    assert StsConfig.from_json(mean_only.to_json()) == mean_only


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"threshold_block": 24}, "odd"),
        ({"homography": [[1, 0], [0, 1]]}, "3x3"),
        ({"homography": [[0, 0, 0], [0, 0, 0], [0, 0, 1]]}, "singular"),
        ({"contact_off_px": 2.0}, "contact_off_px"),
        ({"contact_patch_off_px": 2.0}, "contact_patch_on_px to None"),
        ({"contact_patch_frames": 0}, "contact_patch_frames"),
        ({"border_px": 60}, "border_px"),
        ({"min_area_px": 50, "max_area_px": 10}, "min_area_px"),
    ],
)
def test_bad_values_are_refused_with_what_is_valid(changes, words):
    with pytest.raises(ConfigError, match=words):
        StsConfig(**changes)


def test_unknown_keys_and_presets_name_the_valid_ones():
    with pytest.raises(ConfigError, match="valid keys"):
        StsConfig.from_dict({"image_widht": 160})
    with pytest.raises(ConfigError, match="real"):
        preset("nope")
    assert PRESETS["real"].size == (160, 120)


def test_the_principal_point_is_the_image_centre_unless_given():
    assert np.array_equal(StsConfig().principal_point, [105.5, 59.5])
    given = StsConfig.from_json(StsConfig(principal_point_px=(100.0, 62.5)).to_json())
    assert given.principal_point_px == (100.0, 62.5)  # a JSON list comes back as the pair
    assert np.array_equal(given.principal_point, [100.0, 62.5])
    assert StsConfig(perspective_correction=False).principal_point is None
    for bad in ([1.0], "centre", [1.0, float("nan")]):
        with pytest.raises(ConfigError, match="principal_point_px must be two finite numbers"):
            StsConfig(principal_point_px=bad)  # type: ignore[arg-type]
