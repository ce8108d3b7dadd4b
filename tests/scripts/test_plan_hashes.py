"""The plan-identity tool: the same code gives the same hashes; a changed plan is reported."""

from __future__ import annotations

import json
from pathlib import Path

from scripts.experiments import plan_hashes as H


def test_hashes_are_stable_and_compare_reports_a_difference(tmp_path: Path) -> None:
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert H.main(["--instances", "m3", "--limit", "1", "--out", str(a)]) == 0
    assert H.main(["--instances", "m3", "--limit", "1", "--out", str(b)]) == 0
    assert json.loads(a.read_text()) == json.loads(b.read_text())
    assert H.main(["--compare", str(a), str(b)]) == 0
    b.write_text(json.dumps({"m3[0]": [True, "0" * 64]}))
    assert H.main(["--compare", str(a), str(b)]) == 1
