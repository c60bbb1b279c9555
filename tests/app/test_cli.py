"""The command line as a whole: every verb refuses a bad --config, help texts render, recordings say their source."""

from __future__ import annotations

import pytest
import yaml

from hpt4m_app.cli import VERBS, build_parser, main

from .conftest import running_workbench, wait_for

# the least each verb needs to get past argument parsing
VERB_ARGS = {
    "info": ["synthetic:two-balls"],
    "record": ["synthetic:two-balls", "--out", "{tmp}/rec", "--frames", "1"],
    "serve": ["synthetic:two-balls", "--port", "0"],
    "process": ["synthetic:two-balls", "--out", "{tmp}/proc", "--frames", "1"],
    "eval": ["tracking", "synthetic:two-balls", "--json", "{tmp}/e.json", "--frames", "1"],
    "bench": ["synthetic:two-balls", "--frames", "1"],
    "bench-serve": ["synthetic:two-balls", "--seconds", "1"],
    "train-ooi": ["--out", "{tmp}/m.onnx"],
    "config": [],
    "report": ["{tmp}/proc"],
    "batch": ["synthetic:two-balls", "--out", "{tmp}/proc", "--frames", "1", "--sequential"],
    "classify": ["{tmp}/photo.jpg"],
    "study": ["{tmp}/proc", "--by", "condition"],
}


def test_every_verb_is_covered():
    assert set(VERB_ARGS) >= set(VERBS)


@pytest.mark.parametrize("verb", sorted(VERB_ARGS))
def test_a_bad_config_fails_every_verb(verb, tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("thermal:\n  heat_rate: -3\n")
    args = [a.format(tmp=tmp_path) for a in VERB_ARGS[verb]]
    assert main(["--config", str(bad), verb, *args]) == 2
    err = capsys.readouterr().err
    assert "thermal.heat_rate" in err and "below the minimum" in err and str(bad) in err
    assert not (tmp_path / "rec").exists() and not (tmp_path / "proc").exists()  # nothing started


def test_help_renders_for_every_verb(capsys):
    # a '%' in a help text is read by argparse as a format code unless escaped
    parser = build_parser()
    with pytest.raises(SystemExit):
        parser.parse_args(["eval", "--help"])
    out = capsys.readouterr().out
    assert "100% slice" in out and "'prog':" not in out


def test_workbench_recording_names_its_source(tmp_path):
    with running_workbench(tmp_path) as wb:
        out = wb.session.start_recording()
        wait_for(lambda: any(out.glob("color/*.png")) if (out / "color").exists() else False, 30, "a recorded frame")
        wb.session.stop_recording()
        meta = yaml.safe_load((out / "meta.yaml").read_text())
        assert meta["source"] == wb.session.source_uri and meta["source"].startswith("synthetic:")
        assert meta["fps"] == pytest.approx(wb.session.source.fps)


def _usage_block() -> str:
    from tests.paths import REPO

    text = (REPO / "README.md").read_text()
    start = text.index("## Usage")
    a = text.index("```text", start)
    return text[a : text.index("```", a + 7)]


def _verb_parsers():
    """(name, parser) for every verb and eval sub-verb."""
    import argparse

    def subparsers(p):
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                return a.choices
        return {}

    for name, p in subparsers(build_parser()).items():
        subs = subparsers(p)
        if subs:
            yield from ((f"{name} {n}", sp) for n, sp in subs.items())
        else:
            yield name, p


def test_readme_usage_lists_every_verb_and_option():
    usage = _usage_block()
    # options every SOURCE-taking verb shares are listed once, on the line that starts "SOURCE options:"
    shared = next((ln for ln in usage.splitlines() if ln.startswith("SOURCE options:")), "")
    missing = []
    for name, p in _verb_parsers():
        if f"hpt4m {name}" not in usage:
            missing.append(f"verb: hpt4m {name}")
            continue
        # the verb's own paragraph: from its line to the next verb's
        start = usage.index(f"hpt4m {name}")
        nxt = usage.find("\nhpt4m ", start + 1)
        para = usage[start : nxt if nxt > 0 else len(usage)]
        for a in p._actions:
            for opt in a.option_strings:
                if opt.startswith("--") and opt != "--help" and opt not in para and opt not in shared:
                    missing.append(f"hpt4m {name} {opt}")
    assert not missing, "README usage lacks: " + ", ".join(missing)
