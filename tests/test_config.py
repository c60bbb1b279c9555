"""Config schema and YAML loading."""

import dataclasses

import pytest
import yaml

from hpt4m.config import DEFAULT_CONFIG, Config, check_field, default_yaml_text, load_config, param, save_config, to_dict
from hpt4m.errors import ConfigError


def test_default_yaml_matches_schema():
    # configs/default.yaml is generated from the dataclasses; a stale copy would hide a tunable.
    assert DEFAULT_CONFIG.read_text() == default_yaml_text(), "run `python -m hpt4m_app.settings` to regenerate configs/default.yaml"
    assert load_config() == Config()


def test_every_field_documented():
    def walk(obj):
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if dataclasses.is_dataclass(v):
                yield from walk(v)
            else:
                yield f

    for f in walk(Config()):
        assert f.metadata.get("doc"), f"config field {f.name} has no doc"


def test_user_file_overrides_only_named_keys(tmp_path):
    p = tmp_path / "user.yaml"
    p.write_text("thermal:\n  heat_rate: 0.5\n")
    cfg = load_config(p)
    assert cfg.thermal.heat_rate == 0.5
    assert cfg.thermal.cool_rate == Config().thermal.cool_rate
    assert cfg.tracker == Config().tracker


@pytest.mark.parametrize(
    "text, fragment",
    [
        ("thermal: [1, 2", "malformed YAML at line"),
        ("thermal:\n  heatrate: 0.5\n", "thermal.heatrate: unknown key"),
        ("bogus: 1\n", "bogus: unknown key"),
        ("thermal:\n  heat_rate: fast\n", "thermal.heat_rate: expected a number"),
        ("thermal:\n  heat_rate: 99\n", "above the maximum 10.0"),
        ("thermal:\n  envelope_diameter: -1\n", "below the minimum"),
        ("tracker:\n  kind: magic\n", "not one of helmet, aruco"),
        ("thermal: 3\n", "expected a mapping"),
    ],
)
def test_bad_files_name_file_key_and_rule(tmp_path, text, fragment):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as e:
        load_config(p)
    assert str(p) in str(e.value)
    assert fragment in str(e.value)


def test_missing_file():
    with pytest.raises(ConfigError, match="not found"):
        load_config("/no/such/config.yaml")


def test_save_roundtrip_is_plain_yaml(tmp_path):
    cfg = load_config(overrides={"thermal": {"slice_percent": 40.0}})
    out = tmp_path / "saved.yaml"
    save_config(cfg, out)
    assert "!!python" not in out.read_text()
    assert yaml.safe_load(out.read_text()) == to_dict(cfg)
    assert load_config(out) == cfg


def test_check_field_runtime():
    from hpt4m.config import ThermalConfig

    assert check_field(ThermalConfig, "heat_rate", 1) == 1.0
    with pytest.raises(ConfigError, match="heat_rate"):
        check_field(ThermalConfig, "heat_rate", -0.1)


def test_nested_layers_keep_each_others_keys(tmp_path):
    # default.yaml, then a user file, then overrides, all touching the same sections: each layer changes only
    # the keys it names (a layer that rebuilt its section from the defaults would drop the user file's keys)
    p = tmp_path / "user.yaml"
    p.write_text("thermal:\n  heat_rate: 0.5\n  voxel_size: 0.05\nooi:\n  classifier: onnx\n")
    cfg = load_config(p, overrides={"thermal": {"cool_rate": 0.2}, "ooi": {"search_every": 3}})
    assert (cfg.thermal.heat_rate, cfg.thermal.voxel_size, cfg.thermal.cool_rate) == (0.5, 0.05, 0.2)
    assert (cfg.ooi.classifier, cfg.ooi.search_every) == ("onnx", 3)
    assert cfg.thermal.slice_percent == Config().thermal.slice_percent  # untouched keys keep their defaults
    cfg2 = load_config(p, overrides={"thermal": {"heat_rate": 0.9}})
    assert cfg2.thermal.heat_rate == 0.9 and cfg2.thermal.voxel_size == 0.05  # the later layer wins its key only


def test_dotted_paths_get_and_set_at_any_depth():
    """One helper resolves "section.key" (and deeper) for Engine.set_param and the workbench: validated, coerced."""
    from hpt4m.config import get_path, resolve_path, set_path

    cfg = Config()
    assert set_path(cfg, "thermal.heat_rate", 1) == 1.0 and isinstance(cfg.thermal.heat_rate, float)
    assert get_path(cfg, "thermal.heat_rate") == 1.0
    with pytest.raises(ConfigError, match="above the maximum"):
        set_path(cfg, "thermal.heat_rate", 99.0)
    assert cfg.thermal.heat_rate == 1.0  # a rejected value changes nothing
    with pytest.raises(ConfigError, match="unknown section 'thermo'"):
        get_path(cfg, "thermo.heat_rate")
    with pytest.raises(ConfigError, match="expected SECTION.KEY"):
        get_path(cfg, "thermal")
    with pytest.raises(ConfigError, match="unknown key; thermal has keys"):
        set_path(cfg, "thermal.heat_rat", 1.0)
    with pytest.raises(ConfigError, match="unknown section 'heat_rate'"):
        set_path(cfg, "thermal.heat_rate.x", 1.0)  # heat_rate is no section

    @dataclasses.dataclass
    class Inner:
        iris: float = param(0.5, "An inner knob.", min=0.0, max=1.0)

    @dataclasses.dataclass
    class Outer:
        inner: Inner = dataclasses.field(default_factory=Inner)

    @dataclasses.dataclass
    class Top:
        tracker: Outer = dataclasses.field(default_factory=Outer)

    top = Top()
    assert set_path(top, "tracker.inner.iris", 1) == 1.0 and top.tracker.inner.iris == 1.0
    with pytest.raises(ConfigError, match="tracker.inner.iris: .* above the maximum"):
        set_path(top, "tracker.inner.iris", 2.0)
    with pytest.raises(ConfigError, match="a section, not a parameter"):
        set_path(top, "tracker.inner", 1.0)
    obj, name = resolve_path(top, "tracker.inner.iris")
    assert obj is top.tracker.inner and name == "iris"
