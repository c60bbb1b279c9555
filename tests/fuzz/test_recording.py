"""Fuzzing HPT4M's own recordings: damaged meta.yaml and index.jsonl (values changed, bytes damaged, lines cut)."""

from __future__ import annotations

import json
import shutil

import yaml
from hypothesis import strategies as st

from tests.fuzz import bases
from tests.fuzz.harness import drain, fuzz_pair, mutated_bytes, mutated_doc, scratch


def _case(data) -> None:
    """A valid recording with its meta.yaml's values or index.jsonl's entries changed, or either's bytes damaged:
    only HPT4MError may come out."""
    with scratch() as d:
        folder = shutil.copytree(bases.recording(), d / "r")
        what = data.draw(st.sampled_from(["meta", "index", "meta-bytes", "index-bytes", "image-bytes"]))
        if what == "meta":
            doc = yaml.safe_load((folder / "meta.yaml").read_text())
            (folder / "meta.yaml").write_text(yaml.safe_dump(data.draw(mutated_doc(doc))))
        elif what == "index":
            lines = (folder / "index.jsonl").read_text().splitlines()
            k = data.draw(st.integers(0, len(lines) - 1))
            doc = data.draw(mutated_doc(json.loads(lines[k])))
            lines[k] = json.dumps(doc, allow_nan=True)
            (folder / "index.jsonl").write_text("\n".join(lines) + "\n")
        else:
            if what == "image-bytes":
                p = data.draw(st.sampled_from(sorted(folder.rglob("*.png"))))
            else:
                p = folder / ("meta.yaml" if what == "meta-bytes" else "index.jsonl")
            p.write_bytes(data.draw(mutated_bytes(p.read_bytes())))
        drain(folder)


test_recording_fuzz_quick, test_recording_fuzz_slow = fuzz_pair(_case)
