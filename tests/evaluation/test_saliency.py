"""Saliency of the map's camera view end to end on the simulator, against the true attention density."""

import pytest

from hpt4m.evaluation.thermal import evaluate_thermal
from hpt4m.metrics.saliency import METRICS
from hpt4m.sim import Simulator, load_scene
from hpt4m_app.settings import load_app_config


def test_clustered_map_beats_the_centre_prior_in_every_mode():
    # the subject across the table looks at the drill, left of the image centre and below it
    sim = Simulator(load_scene("clustered"), width=160)
    res = evaluate_thermal((sim.frame(i) for i in range(0, 90)), load_app_config(None), pose="truth",
                           occlusions=("visibility",), saliency_every=10, modes=("thermal", "instant"))
    s = res["saliency"]
    assert s["samples"] >= 8 and s["window_s"] == pytest.approx(1 / 0.34, rel=1e-3)
    prior = s["centre_prior"]
    for mode in ("thermal", "instant"):
        m = s["maps"]["visibility"][mode]
        assert set(METRICS) <= set(m) and m["n"] == s["samples"]
        assert m["NSS"] > prior["NSS"] + 0.5 and m["AUC_Judd"] > prior["AUC_Judd"]
        assert m["CC"] > prior["CC"]
    assert set(s["per_instance"]["visibility"]) == {"thermal", "instant"}


def test_saliency_is_off_by_default():
    sim = Simulator(load_scene("two-balls"), width=160)
    res = evaluate_thermal((sim.frame(i) for i in range(3)), load_app_config(None), pose="truth", occlusions=("none",))
    assert "saliency" not in res
