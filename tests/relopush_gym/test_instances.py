"""The paper's instance files load, round-trip, and malformed files fail with a named field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from relopush_gym.tasks.instances import (
    PAPER_FILES,
    dump_instances,
    dump_line,
    load_instances,
    paper_instance_path,
    parse_line,
)
from relopush_gym.tasks.scenario import ScenarioError


@pytest.mark.parametrize("name", sorted(PAPER_FILES))
def test_every_paper_instance_loads(name: str) -> None:
    scenarios = load_instances(paper_instance_path(name))
    assert len(scenarios) == 100
    n = {"m2": 2, "m3": 3, "m4": 4, "m5": 5, "m6": 6, "m8": 8}[name]
    assert {s.n_boxes for s in scenarios} == {n}


@pytest.mark.parametrize("name", sorted(PAPER_FILES))
def test_load_of_dump_is_identity(name: str, tmp_path: Path) -> None:
    scenarios = load_instances(paper_instance_path(name))
    for s in scenarios[:10]:
        assert parse_line(dump_line(s)) == s
    out = tmp_path / "copy.txt"
    dump_instances(scenarios, out)
    assert load_instances(out) == scenarios


def _mutate(line: str, rng: np.random.Generator) -> str:
    """One random corruption of an instance line (the kinds ReloPush's parser mishandles)."""
    groups = line.split("!")
    kind = rng.integers(12)
    if kind == 0:
        return line[: rng.integers(len(line))]  # truncated
    if kind == 1:
        g = rng.integers(len(groups))
        return "!".join(groups[:g] + groups[g + 1:])  # dropped group
    if kind == 2:
        return line + "!" + groups[rng.integers(len(groups))]  # duplicated group
    tokens = line.replace(";", ",").replace("!", ",").replace(":", ",").split(",")
    tok = tokens[rng.integers(len(tokens))]
    replacement = {3: "nan", 4: "inf", 5: "-1e400", 6: "x1.5", 7: "", 8: tok + "," + tok,
                   9: "1e9", 10: "-0.3", 11: "\u00e9\u20ac"}[int(kind)]
    start = rng.integers(len(line) - len(tok) + 1)
    pos = line.find(tok, int(start))
    if pos < 0:
        pos = line.find(tok)
    return line[:pos] + replacement + line[pos + len(tok):]


def test_instance_file_fuzz(tmp_path: Path, rng: np.random.Generator) -> None:
    lines = [dump_line(s) for name in sorted(PAPER_FILES)
             for s in load_instances(paper_instance_path(name))[:5]]
    outcomes = {"loaded": 0, "rejected": 0}
    for k in range(1200):
        good = [lines[rng.integers(len(lines))] for _ in range(3)]
        bad_line = int(rng.integers(3))
        good[bad_line] = _mutate(good[bad_line], rng)
        path = tmp_path / f"fuzz{k}.txt"
        path.write_text("\n".join(good), encoding="utf-8")
        try:
            load_instances(path)
            outcomes["loaded"] += 1
        except ScenarioError as e:
            outcomes["rejected"] += 1
            assert e.problems, e
            for p in e.problems:
                assert p.line == bad_line + 1 and p.path == str(path), (good[bad_line], p)
                assert p.field, p
    assert outcomes["rejected"] > 800 and outcomes["loaded"] > 0, outcomes


def test_bad_encoding_and_missing_file_are_scenario_errors(tmp_path: Path) -> None:
    raw = tmp_path / "latin1.txt"
    raw.write_bytes(b"mo:b\xe91,1,1,0,4!robot:2,2,0!goal:d1,3,3,0,4!assign:b1,d1")
    with pytest.raises(ScenarioError, match="encoding"):
        load_instances(raw)
    with pytest.raises(ScenarioError, match="cannot read"):
        load_instances(tmp_path / "missing.txt")
