"""The paper's published Tables I-III (mean, std), for ``relopush reproduce`` to print beside ours.

Transcribed from the ReloPush paper's LaTeX source (Tables I, II and III). Table I/II: 100
simulated trials per scenario; Table III: 5 real-robot trials per scenario. ``None`` is the
paper's ``-`` (a quantity the planner does not have).
"""

from __future__ import annotations

Cell = tuple[float, float | None] | None

SCENARIOS = ("m3", "m4", "m5", "m6", "m8")
PLANNERS = ("relopush", "npr", "mp")

#: Table I: success rate S [%].
SUCCESS_PCT: dict[str, tuple[float, float, float]] = {
    "m3": (100, 55, 52), "m4": (100, 100, 73), "m5": (80, 64, 56), "m6": (89, 25, 3),
    "m8": (86, 12, 6)}

#: Table I: planning time T_p [ms], (mean, std) per planner.
T_P_MS: dict[str, tuple[Cell, Cell, Cell]] = {
    "m3": ((40, 4.3), (1864, 141.1), (465, 67.4)),
    "m4": ((86, 3.5), (5376, 131.5), (956, 36.0)),
    "m5": ((146, 6.8), (9034, 581.5), (1175, 117.6)),
    "m6": ((318, 20.8), (14489, 682.3), (1487, 57.4)),
    "m8": ((529, 23.5), (25654, 2205.6), (2073, 149.5))}

#: Table I: total path length L_t [m].
L_T_M: dict[str, tuple[Cell, Cell, Cell]] = {
    "m3": ((32.3, 3.1), (42.1, 5.2), (38.7, 7.3)),
    "m4": ((40.3, 0.8), (45.5, 2.5), (45.1, 2.5)),
    "m5": ((48.3, 3.5), (60.8, 6.5), (61.0, 9.1)),
    "m6": ((77.6, 5.5), (74.5, 15.2), (62.9, 1.0)),
    "m8": ((90.3, 6.0), (105.8, 4.2), (101.6, 3.5))}

#: Table II: prerelocations N_pre.
N_PRE: dict[str, tuple[Cell, Cell, Cell]] = {
    "m3": ((0.9, 0.29), None, None), "m4": ((1.0, 0.0), None, None),
    "m5": ((1.6, 0.49), None, None), "m6": ((3.0, 0.45), None, None),
    "m8": ((4.4, 0.59), None, None)}

#: Table II: blocking-object removals N_obs.
N_OBS: dict[str, tuple[Cell, Cell, Cell]] = {
    "m3": ((0.0, 0.0), (0.0, 0.0), None), "m4": ((0.0, 0.0), (0.0, 0.0), None),
    "m5": ((0.5, 0.52), (1.0, 0.25), None), "m6": ((1.0, 0.0), (0.5, 0.5), None),
    "m8": ((0.6, 0.49), (0.0, 0.0), None)}

#: Table II: pushing length L_p [m].
L_P_M: dict[str, tuple[Cell, Cell, Cell]] = {
    "m3": ((8.4, 0.1), (19.1, 4.4), (17.8, 4.3)),
    "m4": ((8.5, 0.10), (18.1, 0.8), (17.3, 0.9)),
    "m5": ((11.2, 0.5), (29.6, 10.1), (37.6, 7.2)),
    "m6": ((13.9, 0.9), (37.2, 7.8), (35.6, 0.4)),
    "m8": ((23.7, 0.76), (59.3, 3.1), (55.9, 4.0))}

#: Table III (real robot, 5 trials): contact losses N_loss.
N_LOSS: dict[str, tuple[Cell, Cell, Cell]] = {
    "m3": ((0.0, 0.0), (0.6, 0.49), (1.0, 0.0)),
    "m4": ((0.0, 0.0), (0.6, 0.49), (1.0, 0.63)),
    "m5": ((0.0, 0.0), (0.4, 0.49), (0.8, 0.75)),
    "m6": ((0.2, 0.40), (1.4, 0.49), (1.2, 0.40)),
    "m8": ((0.2, 0.4), (2.0, 0.63), (1.6, 0.49))}

#: Table III (real robot): execution time T_e [s].
T_E_S: dict[str, tuple[Cell, Cell, Cell]] = {
    "m3": ((96.6, 0.07), (114.4, 0.49), (104.0, 4.23)),
    "m4": ((121.7, 0.32), (137.4, 1.05), (133.7, 0.37)),
    "m5": ((148.1, 0.66), (154.0, 1.46), (235.8, 1.71)),
    "m6": ((256.2, 3.08), (198.9, 2.74), (182.97, 1.20)),
    "m8": ((274.4, 0.33), (314.9, 2.28), (285.9, 1.40))}


def paper_cell(table: dict[str, tuple[Cell, Cell, Cell]], scenario: str, planner: str,
               digits: int = 1) -> str:
    """The paper's ``mean (std)`` for one scenario and planner, or ``-``."""
    row = table.get(scenario)
    cell = None if row is None else row[PLANNERS.index(planner)]
    if cell is None:
        return "-"
    mean, std = cell
    return f"{mean:.{digits}f}" + ("" if std is None else f" ({std:.{digits}f})")


def paper_success(scenario: str, planner: str) -> str:
    """The paper's S % for one scenario and planner, or ``-``."""
    row = SUCCESS_PCT.get(scenario)
    return "-" if row is None else f"{row[PLANNERS.index(planner)]:.0f}"
