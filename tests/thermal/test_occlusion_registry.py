"""The occlusion seam: options looked up by name in one registry, and a strategy registered here, from a test (no
file in hpt4m/ or app/ edited), accepted by the config, `eval thermal` and `bench`, and run by ThermalMap and Engine."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hpt4m_app.cli import build_parser, main
from hpt4m.config import Config, ThermalConfig, check_field
from hpt4m.engine import Engine
from hpt4m.errors import ConfigError
from tests.helpers import synthetic_frames
from hpt4m.thermal.occlusion import (NearestBlobOcclusion, NoOcclusion, OcclusionStrategy, VisibilityOcclusion,
                                     make_occlusion, occlusion_names, register_occlusion, unregister_occlusion)

BUILTINS = ("visibility", "nearest-blob", "none")


class Blind(OcclusionStrategy):
    """Lets nothing through; records what it was given."""

    def __init__(self, cfg, camera) -> None:
        self.observed = 0
        self.asked: list[int] = []  # candidates per visible() call
        self.resets = 0

    def reset(self) -> None:
        self.resets += 1

    def observe(self, sample) -> None:
        self.observed += 1

    def visible(self, sample, sight):
        k = len(sight.voxels)
        assert sight.points.shape == (k, 3) and 0 <= sight.n_observed <= k and len(sight.rep) == sight.n_observed
        # each observed candidate's representative point is one of this frame's kept points, inside its voxel
        rep = np.stack([sample.x[sight.rep], sample.y[sight.rep], sample.z[sight.rep]], axis=1)
        assert np.all(np.abs(rep - sight.points[: sight.n_observed]) <= sight.store.voxel_size + 1e-5)
        self.asked.append(k)
        return np.zeros(k, dtype=bool)


class SeeAll(OcclusionStrategy):
    """Lets everything through: must heat exactly as the built-in none does."""

    def __init__(self, cfg, camera) -> None:
        pass

    def visible(self, sample, sight):
        return np.ones(len(sight.voxels), dtype=bool)


@pytest.fixture
def register():
    """Register strategies for one test and remove them afterwards (the generated default config lists the names)."""
    added = []

    def add(name, factory):
        register_occlusion(name, factory)
        added.append(name)
        return factory

    yield add
    for name in added:
        unregister_occlusion(name)
    assert occlusion_names() == BUILTINS


@pytest.fixture(scope="module")
def dwell_frames_320():
    """Frames of two-balls 2 s into the first dwell on the left ball (the envelope holds the ball and the bench), 320x240."""
    return synthetic_frames("two-balls", start=60, n=12, width=320, height=240)


def _engine(occlusion: str) -> Engine:
    cfg = Config()
    cfg.thermal.pose = "truth"
    cfg.ooi.stage = False
    eng = Engine(cfg)
    eng.set_param("thermal.occlusion", occlusion)  # validated like a config file: the registry's names
    return eng


def test_the_builtins_are_registered_in_order_default_first():
    assert occlusion_names() == BUILTINS
    assert ThermalConfig().occlusion == occlusion_names()[0]
    cfg = Config()
    kinds = {n: type(make_occlusion(n, cfg.thermal, cfg.camera)) for n in BUILTINS}
    assert kinds == {"visibility": VisibilityOcclusion, "nearest-blob": NearestBlobOcclusion, "none": NoOcclusion}


def test_an_unknown_name_is_a_clear_error_listing_the_options():
    cfg = Config()
    with pytest.raises(ConfigError, match=r"unknown occlusion option 'x-ray'; the options are: visibility, nearest-blob, none"):
        make_occlusion("x-ray", cfg.thermal, cfg.camera)
    with pytest.raises(ConfigError, match=r"'x-ray' is not one of visibility, nearest-blob, none"):
        check_field(ThermalConfig, "occlusion", "x-ray", "thermal.occlusion")
    with pytest.raises(ConfigError, match="not registered; the options are: visibility, nearest-blob, none"):
        unregister_occlusion("x-ray")


def test_registering_twice_or_a_bad_name_or_factory_is_refused(register):
    register("blind", Blind)
    register_occlusion("blind", Blind)  # the same factory again: a no-op
    assert occlusion_names() == BUILTINS + ("blind",)
    with pytest.raises(ConfigError, match="'blind' is already registered"):
        register_occlusion("blind", SeeAll)
    register_occlusion("visibility", VisibilityOcclusion)  # a built-in's own class: the same target as its reference
    with pytest.raises(ConfigError, match="'visibility' is already registered"):
        register_occlusion("visibility", SeeAll)
    register_occlusion("blind", SeeAll, replace=True)
    cfg = Config()
    assert isinstance(make_occlusion("blind", cfg.thermal, cfg.camera), SeeAll)
    with pytest.raises(ConfigError, match="non-empty string"):
        register_occlusion(" padded ", SeeAll)
    with pytest.raises(ConfigError, match="must be callable"):
        register_occlusion("nothing", None)
    assert "nothing" not in occlusion_names()


def test_a_strategy_registered_at_run_time_is_accepted_by_the_schema_and_the_cli(register, tmp_path):
    with pytest.raises(ConfigError):
        check_field(ThermalConfig, "occlusion", "blind")
    register("blind", Blind)
    assert occlusion_names() == BUILTINS + ("blind",)
    assert check_field(ThermalConfig, "occlusion", "blind") == "blind"
    user = tmp_path / "u.yaml"
    user.write_text("thermal:\n  occlusion: blind\n")
    from hpt4m.config import load_config

    assert load_config(user).thermal.occlusion == "blind"
    parser = build_parser()
    assert parser.parse_args(["bench", "synthetic:bench", "--occlusion", "blind"]).occlusion == "blind"
    args = parser.parse_args(["eval", "thermal", "synthetic:bench", "--json", "x.json", "--occlusion", "blind"])
    assert args.occlusion == ["blind"]


def test_a_blind_strategy_from_a_test_leaves_the_engine_map_cold(register, dwell_frames_320):
    made: list[Blind] = []
    register("blind", lambda cfg, camera: made.append(Blind(cfg, camera)) or made[-1])
    eng = _engine("blind")
    for f in dwell_frames_320:
        res = eng.step(f)
    assert len(made) == 1, "one strategy per map and option"
    blind = made[0]
    assert blind.observed == len(dwell_frames_320) and len(blind.asked) == len(dwell_frames_320)
    assert min(blind.asked) > 0  # the envelope held voxels every frame: the strategy, not the geometry, refused them
    assert res.pose is not None and len(res.voxel_heat) == 0 and not res.rois
    eng.reset_map()
    assert blind.resets == 1


def test_a_see_all_strategy_from_a_test_heats_exactly_as_none(register, dwell_frames_320):
    register("see-all", SeeAll)
    heat = {}
    for name in ("see-all", "none", "visibility"):
        eng = _engine(name)
        for f in dwell_frames_320:
            res = eng.step(f)
        heat[name] = res.voxel_heat
    assert len(heat["none"]) > 50
    assert np.array_equal(heat["see-all"], heat["none"])
    assert len(heat["visibility"]) < len(heat["none"])  # the default hides some of the envelope (the bench's far side)


def test_eval_thermal_runs_a_registered_strategy_by_name(register, tmp_path, capsys):
    register("blind", Blind)
    out = tmp_path / "t.json"
    rc = main(["eval", "thermal", "synthetic:two-balls", "--frames", "40", "--stride", "4", "--pose", "truth",
               "--json", str(out), "--occlusion", "blind", "--occlusion", "none", "--no-noise"])
    assert rc == 0
    res = json.loads(out.read_text())
    assert list(res["occlusion"]) == ["blind", "none"]
    assert res["occlusion"]["none"]["xray_heat_fraction"] > 0  # x-ray heat on the hidden bench
    assert res["occlusion"]["blind"]["xray_heat_fraction"] == 0.0  # no heat at all
    assert res["occlusion"]["blind"]["landing_error_m"]["n"] == 0  # and so nowhere for it to land
