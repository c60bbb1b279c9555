"""Fuzzing the .oni reader: damaged bytes of a valid recording (16zT, 16zP and uncompressed depth)."""

from __future__ import annotations

from hypothesis import strategies as st

from tests.fuzz import bases
from tests.fuzz.harness import drain, fuzz_pair, mutated_bytes, scratch, write


def _case(data) -> None:
    """A valid .oni with bytes changed, deleted, inserted or cut (in its header and node records, or anywhere):
    only HPT4MError may come out."""
    valid = bases.oni(data.draw(st.sampled_from(["16zT", "16zP", "NONE"])))
    # half the cases edit the header and node records (the first 400 bytes), half anywhere: the frame records
    header = data.draw(st.sampled_from([400, len(valid)]))
    with scratch() as d:
        drain(write(d / "f.oni", data.draw(mutated_bytes(valid, header=header))))


test_oni_fuzz_quick, test_oni_fuzz_slow = fuzz_pair(_case)
