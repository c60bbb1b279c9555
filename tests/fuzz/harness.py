"""What every fuzz test shares: how many cases (500 in the slow set, a quick subset by default), byte mutations of a
valid file, value mutations of a valid YAML/JSON document, and the rule every reader must keep: open, read every
frame and describe itself, or raise an HPT4MError with a message; never another exception."""

from __future__ import annotations

import contextlib
import copy
import math
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterator

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from hpt4m.errors import HPT4MError

SLOW_CASES, QUICK_CASES = 500, 20
MAX_FRAMES = 12  # frames read per case: the valid inputs hold 3 or 4


def fuzz_settings(n: int) -> settings:
    # no deadline: a case that decodes images takes tens of ms on a loaded 2-core machine; a hang is caught by the
    # test's timeout instead. derandomize: the quick subset is the same every run, and a failure reproduces.
    # no shrinking: a damaged file's shrink takes minutes, and the case as found names the fault well enough
    return settings(max_examples=n, deadline=None, database=None, derandomize=True, print_blob=False,
                    phases=(Phase.explicit, Phase.reuse, Phase.generate),
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def fuzz_pair(body: Callable[[Any], None]) -> tuple[Callable, Callable]:
    """(quick test, slow test) running `body(data)` (it draws with data.draw) on QUICK_CASES / SLOW_CASES cases.
    A hang fails through the timeout."""
    def build(n: int) -> Callable:
        @fuzz_settings(n)
        @given(st.data())
        def test(data) -> None:
            body(data)

        test.__doc__ = body.__doc__
        return test

    return pytest.mark.timeout(240)(build(QUICK_CASES)), pytest.mark.slow(pytest.mark.timeout(3000)(build(SLOW_CASES)))


@contextlib.contextmanager
def scratch() -> Iterator[Path]:
    """A fresh folder for one case, removed after it (hypothesis cases cannot use the function-scoped tmp_path)."""
    with tempfile.TemporaryDirectory(prefix="hpt4m-fuzz-") as d:
        yield Path(d)


# ---------------------------------------------------------------- mutations

INTERESTING_BYTES = (0x00, 0x01, 0x7F, 0x80, 0xFE, 0xFF)


@st.composite
def mutated_bytes(draw, data: bytes, *, header: int = 64) -> bytes:
    """`data` with 1-8 edits: bytes set (half of them inside the first `header` bytes, where the structure is),
    runs deleted, inserted or duplicated, or the tail cut off."""
    b = bytearray(data)
    for _ in range(draw(st.integers(1, 8))):
        if not b:
            break
        n = len(b)
        # sampled_from spreads positions over the range (integers() favours 0, so most edits broke the magic bytes)
        pos = draw(st.one_of(st.sampled_from(range(min(header, n))), st.sampled_from(range(n))))
        op = draw(st.sampled_from(("set", "set", "set", "interesting", "delete", "insert", "duplicate", "truncate")))
        if op == "set":
            b[pos] = draw(st.integers(0, 255))
        elif op == "interesting":
            b[pos] = draw(st.sampled_from(INTERESTING_BYTES))
        elif op == "delete":
            del b[pos: pos + draw(st.integers(1, 16))]
        elif op == "insert":
            b[pos:pos] = draw(st.binary(min_size=1, max_size=16))
        elif op == "duplicate":
            b[pos:pos] = b[pos: pos + draw(st.integers(1, 64))]
        else:
            del b[pos:]
    return bytes(b)


# values a hostile or damaged document may hold in place of a valid one
ODD_NUMBERS = st.sampled_from([0, -1, 1, 2**31, 2**63, -(2**63), 10**12, 1e308, -1e308, math.inf, -math.inf, math.nan,
                               0.5, -0.0, 1e-300])
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=True, allow_infinity=True), ODD_NUMBERS,
                    st.text(max_size=12), st.sampled_from(["../../x", "/etc/passwd", "", "nan", "1e999", "\0", "~"]))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                      st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                      max_leaves=8)


def paths_of(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of a nested dict/list document (its leaves and its inner nodes)."""
    out = [prefix] if prefix else []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += paths_of(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += paths_of(v, prefix + (i,))
    return out


@st.composite
def mutated_doc(draw, doc: Any) -> Any:
    """`doc` (a valid YAML/JSON document) with 1-4 of its values replaced, keys deleted or unknown keys added."""
    doc = copy.deepcopy(doc)
    for _ in range(draw(st.integers(1, 4))):
        paths = paths_of(doc)
        if not paths:
            return draw(VALUES)
        path = draw(st.sampled_from(paths))
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        key = path[-1]
        op = draw(st.sampled_from(("replace", "replace", "replace", "delete", "add")))
        if op == "replace":
            parent[key] = draw(VALUES)
        elif op == "delete":
            del parent[key]
        elif isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=8))] = draw(VALUES)
        else:
            parent.append(draw(VALUES))
    return doc


# ---------------------------------------------------------------- the rule


def drain(uri: Any, **options: Any) -> None:
    """Open `uri`, read up to MAX_FRAMES frames, describe it (info); pass when that works or raises HPT4MError
    with a message. Any other exception propagates and fails the test."""
    from hpt4m.sources import open_source

    try:
        with open_source(str(uri), **options) as src:
            src.on_skip = lambda index, reason: check_message(reason)
            for _ in range(MAX_FRAMES):
                if src.read() is None:
                    break
            src.info()
    except HPT4MError as e:
        check_message(str(e))


def check_message(text: str) -> None:
    assert text.strip(), "an HPT4MError (or a skipped frame's reason) without a message"


def write(path: Path, data: bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path
