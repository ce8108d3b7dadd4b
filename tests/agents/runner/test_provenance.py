"""The one machine description names cores (affinity), CPU, load and the Python."""

from __future__ import annotations

from agents.runner.provenance import load_average, machine, machine_line, usable_cores


def test_machine_description() -> None:
    m = machine()
    assert m["cores"] == usable_cores() >= 1 and m["cpu"] and m["platform"] and m["python"]
    assert len(m["loadavg"]) == 3 == len(load_average())
    line = machine_line(m)
    assert f"{m['cores']} cores" in line and "load average" in line
