"""The Ray backend (local Ray, 2 CPUs) gives the process pool's results, times aside."""

from __future__ import annotations

from pathlib import Path

import pytest

from agents.evaluation import EvalSpec
from agents.runner import instance_ref, run_jobs
from agents.runner.builtin import episode_jobs, plan_jobs

#: Fields that must agree between backends (times, hosts and load may differ).
SAME = ("key", "kind", "index", "seed", "instance", "settings", "success", "failure_reason",
        "total_length_m", "push_length_m", "n_prerelocations", "n_blocker_removals",
        "plan_valid", "n_steps", "execution_time_s", "n_contact_losses", "driven_length_m")


@pytest.mark.slow
def test_ray_and_process_backends_agree(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                        ) -> None:
    pytest.importorskip("ray")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    m3 = instance_ref("m3")
    jobs = plan_jobs([m3], ["relopush"], 2, (4.0, 5.2), 10.0, False)
    jobs += episode_jobs(EvalSpec("ReloPush-m3-v0", 1, instances=m3.path), m3)
    a = run_jobs(jobs, tmp_path / "p.jsonl", "process", 2)
    b = run_jobs(jobs, tmp_path / "r.jsonl", "ray", 2)
    assert a.complete and b.complete and a.n_failed == 0
    for ra, rb in zip(a.records, b.records, strict=True):
        assert {k: ra.get(k) for k in SAME} == {k: rb.get(k) for k in SAME}
    assert len({r["machine"]["host"] for r in b.records}) == 1
