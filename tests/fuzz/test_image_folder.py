"""Fuzzing the image-folder reader (color/ + depth/ PNGs): damaged image bytes, wrong image kinds, odd options."""

from __future__ import annotations

import shutil

from hypothesis import strategies as st

from tests.fuzz import bases
from tests.fuzz.harness import VALUES, drain, fuzz_pair, mutated_bytes, scratch


def _case(data) -> None:
    """A valid color/ + depth/ folder with one to three of its images' bytes damaged (or an image of the other
    kind in its place), and sometimes an odd reader option: only HPT4MError may come out."""
    with scratch() as d:
        folder = shutil.copytree(bases.image_folder(), d / "f")
        files = sorted(p for p in folder.rglob("*.png"))
        for _ in range(data.draw(st.integers(1, 3))):
            p = data.draw(st.sampled_from(files))
            if data.draw(st.booleans()):
                p.write_bytes(data.draw(mutated_bytes(p.read_bytes())))
            else:  # a colour image where depth belongs, or the other way round
                other = folder / ("depth" if p.parent.name == "color" else "color") / p.name
                shutil.copyfile(other, p)
        opts = {}
        if data.draw(st.integers(0, 3)) == 0:
            opts[data.draw(st.sampled_from(["depth_format", "depth_scale", "fps", "fx", "realtime"]))] = data.draw(VALUES)
        drain(folder, **opts)


test_image_folder_fuzz_quick, test_image_folder_fuzz_slow = fuzz_pair(_case)
