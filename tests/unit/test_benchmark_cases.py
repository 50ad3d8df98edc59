"""The benchmark scripts' world cases still build and run on the current code: a refactor
that moves a step stage the profiler wraps (or an array a case reads) fails here, not in
the next benchmark run. Only a few steps; no timing is asserted."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize("name", ["stage4_prof", "scale_2_100"])
def test_a_world_case_runs_a_few_steps_with_its_profile(name: str) -> None:
    from benchmarks.step_throughput import build_case

    case = build_case(name, "controller")
    try:
        out = case.run(20, seed=0)
    finally:
        case.close()
    assert out["steps"] == 20 and out["elapsed_s"] > 0
    assert 0.0 < out["racing_fraction"] <= 1.0
    if name.endswith("_prof"):
        # every wrapped stage was reached at least once: none of them is a stale name
        assert {"sumo.step", "kernel.post", "kernel.observe"} <= set(out["profile_s"])
