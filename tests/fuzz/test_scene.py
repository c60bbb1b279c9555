"""Fuzzing simulator scene files: shipped scenes with values changed, keys dropped or added, bytes damaged."""

from __future__ import annotations

import yaml
from hypothesis import strategies as st

from hpt4m.config import SCENES_DIR
from hpt4m.errors import HPT4MError
from tests.fuzz.harness import check_message, fuzz_pair, mutated_bytes, mutated_doc, scratch

SCENES = sorted(SCENES_DIR.glob("*.yaml"))


def _case(data) -> None:
    """A shipped scene with its values changed (or its YAML bytes damaged), loaded and opened as a source at a
    small size: only HPT4MError may come out."""
    from hpt4m.sim.scene import load_scene
    from hpt4m.sources import open_source

    base = data.draw(st.sampled_from(SCENES))
    with scratch() as d:
        path = d / "scene.yaml"
        if data.draw(st.integers(0, 3)) == 0:
            path.write_bytes(data.draw(mutated_bytes(base.read_bytes(), header=2000)))
        else:
            path.write_text(yaml.safe_dump(data.draw(mutated_doc(yaml.safe_load(base.read_text())))))
        try:
            load_scene(path)
            with open_source(str(path), width=32, height=24) as src:
                src.info()
        except HPT4MError as e:
            check_message(str(e))


test_scene_fuzz_quick, test_scene_fuzz_slow = fuzz_pair(_case)
