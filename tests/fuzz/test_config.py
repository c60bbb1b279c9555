"""Fuzzing the --config loader: configs/default.yaml with values changed, keys dropped or added, bytes damaged."""

from __future__ import annotations

import yaml
from hypothesis import strategies as st

from hpt4m.config import DEFAULT_CONFIG
from hpt4m.errors import HPT4MError
from tests.fuzz.harness import check_message, fuzz_pair, mutated_bytes, mutated_doc, scratch


def _case(data) -> None:
    """The shipped defaults with values changed (or the YAML's bytes damaged), loaded as --config by the engine's
    and the workbench's loaders: only HPT4MError may come out."""
    from hpt4m.config import load_config
    from hpt4m_app.settings import load_app_config

    with scratch() as d:
        path = d / "user.yaml"
        if data.draw(st.integers(0, 3)) == 0:
            path.write_bytes(data.draw(mutated_bytes(DEFAULT_CONFIG.read_bytes(), header=4000)))
        else:
            path.write_text(yaml.safe_dump(data.draw(mutated_doc(yaml.safe_load(DEFAULT_CONFIG.read_text())))))
        for loader in (load_app_config, load_config):
            try:
                loader(path)
            except HPT4MError as e:
                check_message(str(e))


test_config_fuzz_quick, test_config_fuzz_slow = fuzz_pair(_case)
