"""Resuming a precision curriculum across sessions, in whatever stage it was stopped.

A session may end anywhere: inside a stage (killed, or the machine's session ended: the last
checkpoint lies beyond the last stage recorded in ``curriculum.json``), at the ``--timesteps``
cap (``stopped_by: "cap"``), or after a promotion. :func:`resume_curriculum` continues from
the last checkpoint in the right stage, with that stage's env kwargs, its remaining budget
and its promotion gate (the window of training episodes starts empty again: SB3 does not
save it), then goes on through the later stages. Each stage is one call of
:func:`agents.rl.train.resume` (the model reloads from the checkpoint its predecessor
saved). A gated stage that spent its budget without passing ("budget") cannot be resumed.
``new_stage`` appends an ungated stage with the given env kwargs (e.g. a stricter training
test) and trains it. Evaluations always run the entry's own kwargs.
"""

from __future__ import annotations

import collections
from dataclasses import asdict
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from agents.rl.artifacts import PolicyFiles, read_json, write_json
from agents.rl.callbacks import PromotionCallback
from agents.rl.curriculum import Stage, promote
from agents.rl.train import TrainResult, resume

__all__ = ["resume_curriculum"]


class _FreshWindow(BaseCallback):
    """Empties the success window at the start of a stage's session (a loaded model's)."""

    def __init__(self, window: int) -> None:
        super().__init__()
        self.window = window

    def _on_training_start(self) -> None:
        self.model.ep_success_buffer = collections.deque(maxlen=self.window)

    def _on_step(self) -> bool:
        return True


def _next(report: dict[str, Any], steps: int, new_stage: dict[str, Any] | None
          ) -> tuple[int, dict[str, Any] | None]:
    """The stage to continue and its open result entry (None: a fresh entry at ``steps``)."""
    stages, results = report["stages"], report["results"]
    if new_stage is not None:
        if results:  # the stage before ran until the checkpoint
            results[-1]["end"] = max(int(results[-1]["end"]), steps)
        stages.append(asdict(Stage(stages[0]["env_id"], 0, dict(new_stage), gated=False)))
        return len(stages) - 1, None
    if not results or steps > int(results[-1]["end"]):  # stopped inside the next stage
        return len(results), None
    last = results[-1]
    gated = stages[last["stage"]].get("gated", True)
    if last.get("stopped_by") == "promotion" or (gated and last["promoted"]):
        return last["stage"] + 1, None
    if gated and last.get("stopped_by", "budget") == "budget":
        raise ValueError(f"stage {last['stage']} spent its budget without passing; the "
                         "curriculum ended there")
    return last["stage"], last


def resume_curriculum(run_dir: str | Path, timesteps: int | None = None,
                      new_stage: dict[str, Any] | None = None) -> TrainResult:
    """Continue the precision curriculum in ``run_dir`` (see the module docstring).

    Args:
        run_dir: The run.
        timesteps: New total cap (None: the run's own ``--timesteps``, if any).
        new_stage: Env kwargs of a new last, ungated stage.

    Raises:
        ValueError: Not a precision curriculum, or it ended in a stage it did not pass.
        FileNotFoundError: No checkpoint.
    """
    run = Path(run_dir)
    spec = read_json(run / "run.json")
    cfg = spec["config"]
    path = run / "curriculum.json"
    report = read_json(path) if path.is_file() else spec["curriculum"] | {"results": []}
    stages = report["stages"]
    if len({s["env_id"] for s in stages}) != 1:
        raise ValueError(f"{run}: only a precision curriculum (one env id) can be resumed")
    if timesteps is not None:
        cfg["timesteps"] = timesteps
        write_json(run / "run.json", spec)
    total = cfg.get("timesteps")
    state = read_json(run / "checkpoints" / "latest.state.json")
    steps = int(state["num_timesteps"])
    k, entry = _next(report, steps, new_stage)
    result: TrainResult | None = None
    while k < len(stages) and (total is None or steps < total):
        stage = stages[k]
        if entry is None:
            start = int(report["results"][-1]["end"]) if report["results"] else 0
            entry = {"stage": k, "env_id": stage["env_id"], "start": min(start, steps),
                     "end": steps, "promoted": False, "wall_s": float(state["wall_s"])}
            report["results"].append(entry)
        gated = stage.get("gated", True)
        end = int(entry["start"]) + int(stage["max_timesteps"])  # the stage's own budget
        if total is not None:  # an ungated stage trains to the total, a gated one within it
            end = int(total) if not gated else min(end, int(total))
        gate = PromotionCallback(lambda b: promote(b, report["threshold"], report["window"]))
        extra: list[BaseCallback] = [_FreshWindow(int(report["window"]))]
        result = resume(run, None, stage["env_kwargs"], f"{k}:{stage['env_id']}",
                        until=end, extra=extra + ([gate] if gated else []))
        entry |= {"end": result.num_timesteps, "wall_s": result.wall_s,
                  "promoted": gate.promoted_at is not None,
                  "resumed_from": entry.get("resumed_from", []) + [steps],
                  "stopped_by": "promotion" if gate.promoted_at is not None
                  else "cap" if total is not None and result.num_timesteps >= total
                  else "budget"}
        stage["max_timesteps"] = max(int(stage["max_timesteps"]),
                                     int(entry["end"]) - int(entry["start"]))
        write_json(path, report)
        steps, state = result.num_timesteps, {"wall_s": result.wall_s}
        if gated and gate.promoted_at is None:
            break
        k, entry = k + 1, None
    if result is None:
        raise ValueError(f"{run}: nothing left to train (total {total}, at {steps} steps)")
    files = PolicyFiles(result.model_path)
    write_json(files.meta, files.read_meta() | {"curriculum": report})
    return result
