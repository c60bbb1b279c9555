"""Fuzzing the TUM RGB-D reader: damaged rgb.txt / depth.txt lists and intrinsics files."""

from __future__ import annotations

import shutil

import yaml
from hypothesis import strategies as st

from tests.fuzz import bases
from tests.fuzz.harness import drain, fuzz_pair, mutated_bytes, mutated_doc, scratch

ODD_TOKENS = ["nan", "inf", "-inf", "-1", "1e999", "0x10", "", "../../x", "/", "rgb", "depth.txt", "\0", "1e-320"]


def _case(data) -> None:
    """A valid TUM folder whose list files have lines changed (odd timestamps or file names, bytes damaged) or
    whose intrinsics.yaml is changed: only HPT4MError may come out."""
    with scratch() as d:
        folder = shutil.copytree(bases.tum(), d / "t")
        what = data.draw(st.sampled_from(["rgb.txt", "depth.txt", "intrinsics.yaml", "bytes"]))
        if what == "intrinsics.yaml":
            doc = yaml.safe_load((folder / what).read_text())
            (folder / what).write_text(yaml.safe_dump(data.draw(mutated_doc(doc))))
        elif what == "bytes":
            p = folder / data.draw(st.sampled_from(["rgb.txt", "depth.txt", "intrinsics.yaml"]))
            p.write_bytes(data.draw(mutated_bytes(p.read_bytes())))
        else:
            lines = (folder / what).read_text().splitlines()
            for _ in range(data.draw(st.integers(1, 3))):
                k = data.draw(st.integers(0, len(lines) - 1))
                parts = lines[k].split(" ")
                j = data.draw(st.integers(0, max(len(parts) - 1, 0)))
                parts[j] = data.draw(st.one_of(st.sampled_from(ODD_TOKENS), st.text(max_size=10)))
                lines[k] = " ".join(parts)
            (folder / what).write_text("\n".join(lines) + "\n")
        drain(folder)


test_tum_fuzz_quick, test_tum_fuzz_slow = fuzz_pair(_case)
