from dataclasses import replace

from deburr_env.exceptions import ConfigError
from deburr_env.perception.offline.dataset import render_sample
from deburr_env.sim.look import Look, LookConfig, sensor_effects
from deburr_env.sim.scene import Scene

import mujoco
import numpy as np
import pytest


@pytest.fixture(scope="module")
def scene():
    s = Scene()
    yield s
    s.close()


def test_a_workshop_look_leaves_no_trace_on_the_plain_look(scene):
    before = render_sample(scene, 11).rgb
    workshop = render_sample(scene, 11, look=LookConfig(shadow_probability=1.0, clutter_probability=1.0))
    after = render_sample(scene, 11).rgb
    assert np.array_equal(before, after)
    assert not np.array_equal(before, workshop.rgb)
    again = render_sample(scene, 11, look=LookConfig(shadow_probability=1.0, clutter_probability=1.0))
    assert np.array_equal(workshop.rgb, again.rgb)  # one seed, one picture


def test_clutter_never_covers_the_sole_or_the_clamps(scene):
    m = scene.model
    clutter = np.array([g for g in range(m.ngeom) if (m.geom(g).name or "").startswith("clutter_")])
    placed = 0
    for seed in range(2_000_100, 2_000_112):
        s = render_sample(scene, seed, look=LookConfig(clutter_probability=1.0))
        r = scene.renderer
        r.update_scene(scene.data, "wrist_cam")
        r.enable_segmentation_rendering()
        seg = r.render()
        r.disable_segmentation_rendering()
        mask = np.isin(seg[..., 0], clutter) & (seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM)
        placed += int(mask.any())
        assert not (mask & (s.full | s.clamps)).any(), seed
    assert placed >= 10  # clutter was in view in most of them


def test_sensor_effects_darken_the_corners_and_add_the_noise():
    flat = np.full((120, 160, 3), 128, np.uint8)
    look = Look("black", (0.07, 0.07, 0.07), 0.1, 0.2, False, (0.1, 0.1, 0.1), False, False, (0.0, 0.0, 1.0),
                (1.0, 1.0, 1.0), 1.0, {}, blur_px=0.0, motion_px=0.0, vignetting=0.3, noise_std=3.0)
    out = sensor_effects(flat, look, np.random.default_rng(0)).astype(float)
    quiet = sensor_effects(flat, replace(look, noise_std=0.0), np.random.default_rng(0)).astype(float)
    assert quiet[0, 0] == pytest.approx([128 * 0.7] * 3, abs=1.0)  # the corner loses 30 %
    assert np.all(quiet[60, 80] == 128)  # the centre nothing
    assert (out - quiet).std() == pytest.approx(3.0, rel=0.1)


def test_bad_look_factors_are_refused():
    with pytest.raises(ConfigError, match="colours"):
        LookConfig(colours=("purple",))
    with pytest.raises(ConfigError, match="exposure"):
        LookConfig(exposure=(2.0, 1.0))
    with pytest.raises(ConfigError, match="shadow_probability"):
        LookConfig(shadow_probability=1.5)
    with pytest.raises(ConfigError, match="contrast_plate"):
        LookConfig(contrast_plate="yes")  # type: ignore[arg-type]


def test_a_light_sole_lies_on_the_dark_mat_and_stays_apart_from_it_under_bright_light(scene):
    from deburr_env.sim.look import DARK_PLATE_ABOVE

    quiet = dict(clutter_probability=0.0, specks=(0, 0), shadow_probability=0.0, noise_std=(0.0, 0.0))
    for seed in (2_000_200, 2_000_201, 2_000_202):
        s = render_sample(scene, seed, look=LookConfig(colours=("white", "grey"), **quiet))
        assert s.background == "dark_mat" and float(np.dot(scene.look.rgb, (0.299, 0.587, 0.114))) > DARK_PLATE_ABOVE
        plate = ~(s.full | s.clamps)
        lo, hi = np.median(s.rgb[plate]), np.median(s.rgb[s.visible])
        assert hi > 2.5 * lo and hi - lo > 40, (seed, s.lighting, lo, hi)  # apart at every light level
        r = np.asarray(scene.look.rgb)
        assert r.max() / r.min() < 1.07  # a grey sole stays grey: one brightness factor, a slight hue
    same = render_sample(scene, 2_000_200, look=LookConfig(colours=("white",), contrast_plate=False, **quiet))
    assert same.background in ("aluminium", "felt")
    dark = render_sample(scene, 2_000_200, look=LookConfig(colours=("black",), **quiet))
    assert dark.background in ("aluminium", "felt")  # a black sole keeps the light plate


def test_the_env_draws_a_workshop_look_per_episode_and_refuses_a_bad_one():
    from deburr_env.envs.sole_deburr import SoleDeburrEnv

    env = SoleDeburrEnv(look="workshop", reclamp=False)
    env.reset(seed=3)
    first = env.scene.look
    assert first is not None and env.scene.render().shape == (480, 640, 3)
    env.reset(seed=3)
    assert env.scene.look == first  # one seed, one look
    env.close()
    plain = SoleDeburrEnv()
    plain.reset(seed=3)
    assert plain.scene.look is None
    plain.close()
    with pytest.raises(ConfigError, match="look"):
        SoleDeburrEnv(look="studio")


def test_a_yaml_file_changes_the_look_factors_and_bad_ones_are_named(tmp_path):
    from deburr_env.sim.look import look_config_from_yaml

    good = tmp_path / "look.yaml"
    good.write_text("exposure: [1.0, 2.0]\ncolours: [white, beige]\nshadow_probability: 1.0\n")
    cfg = look_config_from_yaml(good)
    assert cfg.exposure == (1.0, 2.0) and cfg.colours == ("white", "beige") and cfg.shadow_probability == 1.0
    assert cfg.noise_std == LookConfig().noise_std
    (tmp_path / "typo.yaml").write_text("exposre: [1.0, 2.0]\n")
    with pytest.raises(ConfigError, match="exposre"):
        look_config_from_yaml(tmp_path / "typo.yaml")
    (tmp_path / "range.yaml").write_text("blur_px: [3.0, 1.0]\n")
    with pytest.raises(ConfigError, match="blur_px"):
        look_config_from_yaml(tmp_path / "range.yaml")
    with pytest.raises(ConfigError, match="cannot read"):
        look_config_from_yaml(tmp_path / "missing.yaml")
