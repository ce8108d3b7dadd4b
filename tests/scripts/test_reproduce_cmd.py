"""``relopush reproduce`` end to end on a tiny size: the page, its figures, no ``nan``."""

from __future__ import annotations

from pathlib import Path

import pytest

from scripts.cli import main, reproduce_cmd

TINY = reproduce_cmd.Sizes("quick", 1, 1, 5.0, 1, 1, (2,), 1)


@pytest.mark.slow
def test_reproduce_writes_the_page_from_its_own_run(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(reproduce_cmd, "QUICK", TINY)
    monkeypatch.setattr(reproduce_cmd, "FILES", ("m3", "m4"))
    monkeypatch.setattr(reproduce_cmd, "REPRODUCED_FILES", ("m4",))
    figures, doc = tmp_path / "figures", tmp_path / "docs" / "results.md"
    figures.mkdir()
    (figures / "results_stale.png").write_bytes(b"old")
    (figures / "keep.png").write_bytes(b"not ours")
    rc = main(["reproduce", "--quick", "--workers", "1", "--results", str(tmp_path / "out"),
               "--doc", str(doc), "--figures", str(figures)])
    assert rc == 0
    page = doc.read_text()
    for title in ("Table I", "Table II", "Table III", "Expert execution", "Random layouts",
                  "Notes and deviations"):
        assert f"## {title}" in page
    assert "nan" not in page and "| m4 | ReloPush | 1 | 100 | 100 |" in page
    assert "| m4 | NPR |" in page and "| m4 | MP |" in page
    names = sorted(p.name for p in figures.iterdir())
    assert names == ["keep.png", "results_execution_m8.png", "results_fig4_planning_time.png",
                     "results_fig5_m4.png", "results_fig5_m6.png"]
    for name in names[1:]:
        assert f"../figures/{name}" in page and (figures / name).stat().st_size > 10_000
    assert not list(tmp_path.rglob("*.part"))
    out = capsys.readouterr().out
    assert "tables_relopush: 2 jobs" in out and "wrote" in out
