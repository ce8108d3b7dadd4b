"""Reader and writer for the paper's instance format (one scenario per line).

A line holds four ``!``-separated groups ``header:body``::

    mo:b1,1.03,1.49,0,4;b2,...!robot:1.96,2.46,1.5708!goal:d1,3.60,1.51,0,4;...!assign:b1,d2;...

Units are metres and radians. :func:`load_instances` validates every line and raises one
:class:`~relopush_gym.tasks.scenario.ScenarioError` that names the file, line and field of every
problem; nothing is returned for a file with any bad line. ``parse_line(dump_line(s)) == s``.
"""

from __future__ import annotations

import math
from functools import lru_cache
from importlib import resources
from pathlib import Path

from relopush_gym.files import write_text
from relopush_gym.specs import BoxSpec, CarSpec, Workspace
from relopush_gym.tasks.scenario import Placement, Problem, Scenario, ScenarioError, fit_goals

#: Paper scenario name -> bundled instance file (BSD-3, licence in ``relopush_gym/data``).
PAPER_FILES = {
    "m2": "data_2o1r.txt",
    "m3": "data_3o_2.txt",
    "m4": "data_4o.txt",
    "m5": "data_5o.txt",
    "m6": "data_6o2.txt",
    "m8": "data_8o.txt",
}
_HEADERS = ("mo", "robot", "goal", "assign")


class _LineError(Exception):
    def __init__(self, field: str, value: str, reason: str) -> None:
        self.problem = Problem(field, value, reason)


def _number(text: str, field: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise _LineError(field, repr(text), "not a number") from None
    if not math.isfinite(value):
        raise _LineError(field, repr(text), "not a finite number")
    return value


def _placements(body: str, group: str) -> tuple[Placement, ...]:
    out = []
    for k, item in enumerate(filter(None, body.split(";"))):
        parts = item.split(",")
        if len(parts) != 5:
            raise _LineError(f"{group}[{k}]", repr(item), "expected name,x,y,th,n_sides")
        name = parts[0].strip()
        if not name:
            raise _LineError(f"{group}[{k}].name", repr(item), "empty name")
        x, y, th = (
            _number(v, f"{group}.{name}.{f}")
            for v, f in zip(parts[1:4], ("x", "y", "th"), strict=True)
        )
        n = _number(parts[4], f"{group}.{name}.n_sides")
        if n != int(n) or n < 1:
            raise _LineError(f"{group}.{name}.n_sides", parts[4], "must be a positive integer")
        out.append(Placement(name, x, y, th, int(n)))
    return tuple(out)


def _groups(line: str) -> dict[str, str]:
    groups: dict[str, str] = {}
    for chunk in line.strip().split("!"):
        head, sep, body = chunk.partition(":")
        if not sep or head not in _HEADERS:
            expected = f"expected one of {_HEADERS} as header:body"
            raise _LineError("group", repr(chunk[:40]), expected)
        if head in groups:
            raise _LineError(head, "", "group appears twice")
        groups[head] = body
    missing = [h for h in _HEADERS if h not in groups]
    if missing:
        raise _LineError(",".join(missing), "", "missing group")
    return groups


def _scenario_from_groups(g: dict[str, str], workspace: Workspace, car: CarSpec,
                          box_spec: BoxSpec) -> Scenario:
    robot_txt = g["robot"].split(";")[0].split(",")
    if len(robot_txt) != 3:
        raise _LineError("robot", repr(g["robot"]), "expected x,y,yaw")
    fields = ("x", "y", "yaw")
    robot = tuple(_number(v, f"robot.{f}") for v, f in zip(robot_txt, fields, strict=True))
    pairs = []
    for k, item in enumerate(filter(None, g["assign"].split(";"))):
        parts = [p.strip() for p in item.split(",")]
        if len(parts) != 2 or not all(parts):
            raise _LineError(f"assign[{k}]", repr(item), "expected box,goal")
        pairs.append((parts[0], parts[1]))
    return Scenario(
        boxes=_placements(g["mo"], "mo"),
        goals=_placements(g["goal"], "goal"),
        assignment=tuple(pairs),
        robot=(robot[0], robot[1], robot[2]),
        workspace=workspace,
        car=car,
        box_spec=box_spec,
    )


def parse_line(
    line: str,
    workspace: Workspace | None = None,
    car: CarSpec | None = None,
    box_spec: BoxSpec | None = None,
) -> Scenario:
    """Parse one instance line; raises :class:`ScenarioError` naming the bad field."""
    try:
        return _scenario_from_groups(
            _groups(line), workspace or Workspace(), car or CarSpec(), box_spec or BoxSpec()
        )
    except _LineError as e:
        raise ScenarioError([e.problem]) from None


def _fmt(v: float) -> str:
    return repr(float(v))


def dump_line(s: Scenario) -> str:
    """Write ``s`` as one instance line (floats in full ``repr`` precision, no newline)."""
    def group(items: tuple[Placement, ...]) -> str:
        return ";".join(f"{p.name},{_fmt(p.x)},{_fmt(p.y)},{_fmt(p.th)},{p.n_sides}" for p in items)

    robot = ",".join(_fmt(v) for v in s.robot)
    assign = ";".join(f"{a},{b}" for a, b in s.assignment)
    return f"mo:{group(s.boxes)}!robot:{robot}!goal:{group(s.goals)}!assign:{assign}"


def parse_text(text: str, path: str = "<input>", **kwargs: Workspace | CarSpec | BoxSpec
               ) -> list[Scenario]:
    """Parse every non-empty line of ``text``; one error lists all bad lines by number."""
    scenarios, problems = [], []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            scenarios.append(parse_line(line, **kwargs))  # type: ignore[arg-type]
        except ScenarioError as e:
            problems += [Problem(p.field, p.value, p.reason, number, path) for p in e.problems]
    if problems:
        raise ScenarioError(problems)
    return scenarios


def load_instances(path: str | Path, **kwargs: Workspace | CarSpec | BoxSpec) -> list[Scenario]:
    """Load an instance file; line k (0-based) is instance k. Raises :class:`ScenarioError`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError([Problem("encoding", str(p), f"not UTF-8 text: {e.reason}")]) from None
    except OSError as e:
        raise ScenarioError([Problem("path", str(p), f"cannot read: {e.strerror}")]) from None
    return parse_text(text, str(p), **kwargs)


def paper_instance_path(name: str) -> Path:
    """Path of the bundled paper instance file for scenario ``name`` (``"m3"`` ... ``"m8"``)."""
    if name not in PAPER_FILES:
        raise KeyError(f"unknown paper scenario {name!r}; known: {sorted(PAPER_FILES)}")
    return Path(str(resources.files("relopush_gym.tasks") / "data" / PAPER_FILES[name]))


def resolve_instance_file(name: str | Path) -> Path:
    """The instance file ``name`` names: ``m2`` .. ``m8``, a bundled file's name, or a path.

    The project's one resolver of instance-file arguments (the CLI, the runner, the tests).

    Raises:
        FileNotFoundError: No such file, and not a bundled name.
        ValueError: The path exists but is not a regular file.
    """
    text = str(name)
    if text in PAPER_FILES:
        return paper_instance_path(text)
    path = Path(text)
    by_file = {v: k for k, v in PAPER_FILES.items()}
    if not path.exists() and path.name in by_file:
        return paper_instance_path(by_file[path.name])
    if not path.exists():
        raise FileNotFoundError(f"instance file {text!r} not found (or use m2..m8)")
    if not path.is_file():
        raise ValueError(f"instance file {text!r} is not a regular file")
    return path


@lru_cache(maxsize=32)
def load_scenarios(name: str, workspace: tuple[float, float] = (4.0, 5.2)
                   ) -> tuple[Scenario, ...]:
    """Every instance of ``name`` in a ``workspace`` (width, height [m]) room; cached.

    Goals are fitted inside the walls (:func:`~relopush_gym.tasks.scenario.fit_goals`).
    """
    ws = Workspace(*workspace)
    return tuple(fit_goals(s) for s in load_instances(resolve_instance_file(name), workspace=ws))


def dump_instances(scenarios: list[Scenario], path: str | Path) -> None:
    """Write ``scenarios`` one per line, atomically (:func:`relopush_gym.files.write_text`)."""
    write_text(path, "\n".join(dump_line(s) for s in scenarios))
