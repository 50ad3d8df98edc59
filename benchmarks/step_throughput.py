"""Step throughput of coopdrive against bare libsumo and highway-env, in one run.

Cases (each in its own spawned process: libsumo is one simulation per process):
  (a) floor     bare libsumo on the urban track: 2 moved cars, step + moves + reads;
      floor_boxes  the same plus 2 boxes as stopped SUMO vehicles, as in stage 4;
  (b) stage4    WorldBatch(stage4_bidirectional, agents=blue, red): full world step;
      stage4_prof  the same with perf_counter wrappers: where the time goes;
  (c) vec{B}    agents.training.vec_env.BatchedVecEnv(stage1_blue_solo, B worlds), B = 8, 16, 32;
  (d) highway   gymnasium.make("racetrack-v0"), random actions, no rendering;
  scale_{n}_{k} n agent AVs in one world with k SUMO background cars (n = 2, 8, 32;
                k = 0, 100): microseconds per agent-step;
  (e) traffic_floor  bare libsumo with the same ~100 cars: step + every car's pose read,
      beside scale_2_100 (2 AVs + the same cars in the world); traffic_floor_avs the
      same plus 2 cars moved along the lanes (what SUMO does for the world's 2 AVs).
Repetitions are interleaved (round-robin in a shuffled order) and reported as medians.
Run ``python benchmarks/step_throughput.py --help``; see benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import random
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

if __package__:  # python -m benchmarks.step_throughput
    from benchmarks import _common as common
else:  # python benchmarks/step_throughput.py
    import _common as common

VEC_SIZES = (8, 16, 32)
SCALE_AVS = (2, 8, 32)
SCALE_BG = (0, 100)
# steps per repetition (default, --quick) and untimed warm-up steps. A coopdrive
# repetition starts a new episode (seed = repetition number, the same for every case):
# a step costs more in the curves (SUMO's moveToXY there), so every case measures the
# same stretch of the lap; 700 steps are about one lap of the 2-AV stage-4 race
STEPS = {
    "floor": (10000, 2000, 300),
    "stage4": (700, 150, 30),
    "vec": (700, 150, 10),
    "highway": (40, 8, 3),
    "scale": (700, 150, 20),
    "traffic": (700, 150, 20),
}
WARM_SEED = 10_000
REPS = (7, 2)
HIGHWAY_STEPS_GOAL_RATIO = 50.0
VEC_GOAL_STEPS_PER_S = 20000.0
TRAFFIC_GOAL_RATIO = 1.5  # world step with 2 AVs + the cars / bare libsumo with the cars
TRAFFIC_CARS = 100


def case_names() -> list[str]:
    """Every case of a run, in start-up order (stage4 first: it fills numba's cache)."""
    names = ["stage4", "stage4_prof", "floor", "floor_boxes", "highway"]
    names += ["traffic_floor", "traffic_floor_avs"]
    names += [f"vec{b}" for b in VEC_SIZES]
    names += [f"scale_{n}_{k}" for n in SCALE_AVS for k in SCALE_BG]
    return names


def _family(name: str) -> str:
    for fam in ("stage4", "vec", "scale", "floor", "traffic"):
        if name.startswith(fam):
            return fam
    return name


# -- the cases -------------------------------------------------------------------------
class WorldCase:
    """(b) and the scaling table: WorldBatch with every AV an agent, driven by the cheap
    controller (or random actions); only world.step() is timed."""

    def __init__(self, name: str, actions: str) -> None:
        from cosim.scenario.loader import load_scenario
        from cosim.world.batch import WorldBatch

        self._tmp = None
        if name.startswith("stage4"):
            cfg = load_scenario(common.SCENARIOS / "stage4_bidirectional.toml")
            n_bg = 0
        else:
            _, n_avs, n_bg = name.removesuffix("_prof").split("_")
            self._tmp = tempfile.TemporaryDirectory(prefix="coopdrive_bench_")
            cfg = load_scenario(common.write_many_av_scenario(Path(self._tmp.name), int(n_avs)))
            n_bg = int(n_bg)
        self.world = WorldBatch(cfg, 1, agents=cfg.vehicle_names)
        self.n_agents = len(self.world.agent_names)
        self.ctl = (
            common.CheapController(self.world)
            if actions == "controller"
            else common.RandomActions((1, self.n_agents, 2), seed=0)
        )
        self.bg = common.BackgroundTraffic(self.world, n_bg)
        self.prof = common.Profiler() if name.endswith("_prof") else None
        if self.prof is not None:
            self._instrument(self.prof)

    def _instrument(self, prof: common.Profiler) -> None:
        """Wrap the world's stages (module functions too: this process is ours): SUMO's
        calls, the fused step's three kernels, and the Python around them."""
        import cosim.world.step_state as kernels

        w, sumo, geo = self.world, self.world.sumo, self.world.geometry
        stages: tuple[tuple[Any, str, str], ...] = (
            (w, "_push_to_sumo", "sumo.move"),
            (sumo, "move_front", "sumo.move"),
            (sumo, "step", "sumo.step"),
            (sumo, "read_cars", "sumo.read"),
            (kernels, "front", "kernel.front"),
            (kernels, "dynamics", "kernel.front"),
            (kernels, "post", "kernel.post"),
            (kernels, "observe", "kernel.observe"),
            (geo, "set_sumo_cars", "rest.sumo_rects"),
            (w, "_check_actions", "rest.checks"),
            (w.episodes, "retry_waiting", "rest.checks"),
            (w.episodes, "handle_crashes", "rest.crashes"),
        )
        for owner, attr, label in stages:
            setattr(owner, attr, prof.wrap(label, getattr(owner, attr)))

    def run(self, n: int, seed: int) -> dict[str, Any]:
        """Reset with `seed`, then n world steps; an episode that ends is restarted untimed."""
        w, ctl, bg, now = self.world, self.ctl, self.bg, time.perf_counter
        w.reset(seed=seed)
        bg.populate()
        if self.prof is not None:
            self.prof.reset()
        crashes0 = int(w.vehicles.crashes.sum())
        elapsed, racing = 0.0, 0
        for _ in range(n):
            acts = ctl.actions()
            t0 = now()
            res = w.step(acts)
            elapsed += now() - t0
            racing += int((w.vehicles.status == 0).sum())
            bg.after_step()
            if res.over.any():
                w.reset_worlds(np.flatnonzero(res.over))
        out: dict[str, Any] = {
            "elapsed_s": elapsed,
            "steps": n,
            "agent_steps": n * self.n_agents,
            "racing_fraction": racing / (n * w.N),
            "crashes": int(w.vehicles.crashes.sum()) - crashes0,
            "background_cars": bg.mean_present(),
        }
        if self.prof is not None:
            out["profile_s"] = dict(self.prof.seconds)
        return out

    def close(self) -> None:
        """Close SUMO and remove the temporary scenario files."""
        self.world.close()
        if self._tmp is not None:
            self._tmp.cleanup()


class VecCase:
    """(c) the SB3 VecEnv over B batched worlds; vec.step() is timed (auto-resets inside)."""

    def __init__(self, n_worlds: int, actions: str) -> None:
        from agents.training.vec_env import BatchedVecEnv

        self.vec = BatchedVecEnv(
            common.SCENARIOS / "stage1_blue_solo.toml", n_worlds=n_worlds, trainee="blue"
        )
        self.n_agents = n_worlds
        world = self.vec.core.world
        self.ctl = (
            common.CheapController(world)
            if actions == "controller"
            else common.RandomActions((n_worlds, 1, 2), seed=0)
        )

    def run(self, n: int, seed: int) -> dict[str, Any]:
        """Reset with `seed`, then n vec-env steps of all B worlds."""
        vec, now, elapsed = self.vec, time.perf_counter, 0.0
        vec.seed(seed)
        vec.reset()
        for _ in range(n):
            acts = self.ctl.actions().reshape(self.n_agents, 2)
            t0 = now()
            vec.step(acts)
            elapsed += now() - t0
        return {"elapsed_s": elapsed, "steps": n, "agent_steps": n * self.n_agents}

    def close(self) -> None:
        """Close SUMO."""
        self.vec.close()


def build_case(name: str, actions: str) -> Any:
    """The runner object of case `name`."""
    if name.startswith("traffic_floor"):
        return common.TrafficFloorCase(TRAFFIC_CARS, avs=name.endswith("_avs"))
    if name.startswith("floor"):
        return common.FloorCase(obstacles=name == "floor_boxes")
    if name == "highway":
        return common.HighwayCase()
    if name.startswith("vec"):
        return VecCase(int(name[3:]), actions)
    return WorldCase(name, actions)


def _worker(name: str, quick: bool, actions: str, conn: Any) -> None:
    """Child process: build the case, warm up, then run one repetition per 'run' message."""
    case = None
    try:
        steps, quick_steps, warm = STEPS[_family(name)]
        n = quick_steps if quick else steps
        t0 = time.perf_counter()
        case = build_case(name, actions)
        case.run(warm, WARM_SEED)
        conn.send(("ready", {"setup_s": time.perf_counter() - t0}))
        while True:
            msg = conn.recv()
            if msg[0] != "run":
                break
            conn.send(("result", case.run(n, msg[1])))
    except Exception:
        conn.send(("error", traceback.format_exc()))
    finally:
        if case is not None:
            case.close()
        conn.close()


def _ask(workers: dict[str, Any], name: str, msg: tuple | None, want: str) -> Any:
    """Send `msg` (if any) to worker `name` and return its answer of kind `want`; exit with
    the worker's traceback (or its death) otherwise."""
    conn = workers[name][1]
    try:
        if msg is not None:
            conn.send(msg)
        kind, info = conn.recv()
    except (EOFError, OSError):
        kind, info = "error", f"the process died (exit code {workers[name][0].exitcode})"
    if kind != want:
        sys.exit(f"case {name} failed:\n{info}")
    return info


# -- the parent ------------------------------------------------------------------------
def _start(ctx: Any, names: list[str], args: argparse.Namespace) -> dict[str, Any]:
    """Start the workers (the first alone: it fills numba's cache) and wait until ready.
    Daemon processes: a failure in the parent leaves none behind."""
    workers: dict[str, Any] = {}
    batches = [names[:1], names[1:]]
    for batch in batches:
        for name in batch:
            here, there = ctx.Pipe()
            proc = ctx.Process(
                target=_worker, args=(name, args.quick, args.actions, there), daemon=True
            )
            proc.start()
            workers[name] = (proc, here)
        for name in batch:
            _ask(workers, name, None, "ready")
    return workers


def run_all(args: argparse.Namespace) -> dict[str, Any]:
    """Every case, interleaved; per-case lists of repetition results."""
    names = case_names()
    ctx = mp.get_context("spawn")
    t0 = time.perf_counter()
    workers = _start(ctx, names, args)
    setup_s = time.perf_counter() - t0
    reps = REPS[1] if args.quick else REPS[0]
    if args.reps is not None:
        reps = args.reps
    results: dict[str, list[dict[str, Any]]] = {n: [] for n in names}
    order = list(names)
    shuffle = random.Random(0)
    for rep in range(reps):
        shuffle.shuffle(order)
        for name in order:
            results[name].append(_ask(workers, name, ("run", rep), "result"))
    for proc, conn in workers.values():
        conn.send(("stop",))
        proc.join(timeout=30)
    return {"results": results, "setup_s": setup_s, "reps": reps,
            "measure_s": time.perf_counter() - t0 - setup_s}  # fmt: skip


# -- the report ------------------------------------------------------------------------
def _rates(reps: list[dict[str, Any]], key: str = "steps") -> list[float]:
    return [r[key] / r["elapsed_s"] for r in reps if r["elapsed_s"] > 0]


def _paired(num: list[dict], den: list[dict], kn: str = "steps", kd: str = "steps") -> dict:
    """Spread of per-round ratios (the rounds interleave, so pairs share the machine's mood)."""
    return common.spread(a / b for a, b in zip(_rates(num, kn), _rates(den, kd), strict=False))


def _fmt(x: float, unit: str = "") -> str:
    return f"{x:,.0f}{unit}" if x >= 100 else f"{x:.3g}{unit}"


def _profile(reps: list[dict[str, Any]]) -> dict[str, float]:
    """Median exclusive time per label [us per step]; 'rest.other' = the unwrapped rest."""
    per: dict[str, list[float]] = {}
    for r in reps:
        labels = dict(r["profile_s"])
        labels["rest.other"] = r["elapsed_s"] - sum(labels.values())
        labels["total"] = r["elapsed_s"]
        for k, v in labels.items():
            per.setdefault(k, []).append(v / r["steps"] * 1e6)
    return {k: common.spread(v)["median"] for k, v in per.items()}


def _traffic_ratio(cases: dict, res: dict, ratios: dict, bare: str = "traffic_floor") -> None:
    """(e): the world with 2 AVs among ~100 SUMO cars against bare libsumo with the cars."""
    name = f"scale_2_{TRAFFIC_CARS}"
    world_us = cases[name]["us_per_step"]["median"]
    bare_us = cases[bare]["us_per_step"]["median"]
    paired = common.spread(
        (w["elapsed_s"] / w["steps"]) / (b["elapsed_s"] / b["steps"])
        for w, b in zip(res[name], res[bare], strict=False)
    )
    key = "traffic_world_over_bare" + bare[len("traffic_floor") :]
    ratios[key] = world_us / bare_us
    ratios[f"{key}_paired"] = paired
    cars_w = float(np.mean([x["background_cars"] for x in res[name]]))
    cars_b = float(np.mean([x["background_cars"] for x in res[bare]]))
    if bare.endswith("_avs"):
        print(
            f"  (e)/(e')     = {world_us / bare_us:7.2f}x   "
            f"[{paired['min']:.2f} - {paired['max']:.2f}]   the same world step / bare libsumo "
            f"with the cars and 2 moved AVs {bare_us:,.0f} us"
        )
        return
    print(
        f"  (e)          = {world_us / bare_us:7.2f}x   "
        f"[{paired['min']:.2f} - {paired['max']:.2f}]"
        f"   goal <= {TRAFFIC_GOAL_RATIO}x: world step with 2 AVs + {cars_w:.0f} SUMO cars "
        f"{world_us:,.0f} us / bare libsumo with {cars_b:.0f} cars {bare_us:,.0f} us"
    )


def report(machine: dict, raw: dict, args: argparse.Namespace, total_s: float) -> dict:
    """Print the results; return them as one JSON-ready dict."""
    res = raw["results"]
    cases = {
        n: {
            "steps_per_s": common.spread(_rates(r)),
            "agent_steps_per_s": common.spread(_rates(r, "agent_steps")),
            "us_per_step": common.spread(r_["elapsed_s"] / r_["steps"] * 1e6 for r_ in r),
            "reps": r,
        }
        for n, r in res.items()
    }
    med = {n: c["steps_per_s"]["median"] for n, c in cases.items()}
    m = machine
    print(
        f"coopdrive step throughput: {raw['reps']} interleaved repetitions per case, "
        f"medians [min - max]; actions: {args.actions}"
    )
    print(
        f"machine: {m['cpu_model']}, {m['cpu_count']} CPUs ({m['cpu_usable']} usable, "
        f"load {m['load_avg_1min']:.2f}); Python {m['python']}, numpy {m['numpy']}, "
        f"numba {m['numba']}, libsumo {m['libsumo']}, gymnasium {m['gymnasium']}, "
        f"highway-env {m['highway-env']}, SB3 {m['stable-baselines3']}, torch {m['torch']}"
    )
    print()

    def line(label: str, name: str, key: str = "steps_per_s", unit: str = "steps/s") -> None:
        sp = cases[name][key]
        us = cases[name]["us_per_step"]["median"]
        print(
            f"{label:<44} {_fmt(sp['median']):>9} {unit:<13} "
            f"[{_fmt(sp['min'])} - {_fmt(sp['max'])}]   {_fmt(us)} us/step"
        )

    line("(a) bare libsumo floor, 2 moved cars", "floor")
    line("    the same + 2 boxes (stopped SUMO cars)", "floor_boxes")
    line("(b) coopdrive stage-4 world step, 2 AVs", "stage4")
    prof = _profile(res["stage4_prof"])
    cats = {
        "SUMO (step, moves, reads)": ("sumo.step", "sumo.move", "sumo.read"),
        "kernels (front, post, observe)": ("kernel.front", "kernel.post", "kernel.observe"),
        "rest (checks, crashes, SUMO rects, other)": (
            "rest.checks", "rest.crashes", "rest.sumo_rects", "rest.other",
        ),
    }  # fmt: skip
    print(f"    where the time goes (instrumented run: {prof['total']:.0f} us/step):")
    for cat, labels in cats.items():
        us = sum(prof[k] for k in labels)
        parts = ", ".join(f"{prof[k]:.0f}" for k in labels)
        print(f"      {cat:<50} {us:5.0f} us  {100 * us / prof['total']:4.0f} %   ({parts})")
    for b in VEC_SIZES:
        line(f"(c) BatchedVecEnv stage 1, B = {b}", f"vec{b}", "agent_steps_per_s",
             "agent-steps/s")  # fmt: skip
    line("(d) highway-env racetrack-v0", "highway")
    line(f"(e) {TRAFFIC_CARS} SUMO cars, bare libsumo", "traffic_floor")
    line("    the same + 2 moved AVs (as (a))", "traffic_floor_avs")
    line("    2 AVs + the same cars in the world", f"scale_2_{TRAFFIC_CARS}")
    ratios = {
        "b_over_d": med["stage4"] / med["highway"],
        "b_over_d_paired": _paired(res["stage4"], res["highway"]),
        "b_over_a": med["stage4"] / med["floor"],
        "b_over_a_paired": _paired(res["stage4"], res["floor"]),
    }
    for b in VEC_SIZES:
        ratios[f"c{b}_over_20000"] = (
            cases[f"vec{b}"]["agent_steps_per_s"]["median"] / VEC_GOAL_STEPS_PER_S
        )
    print()
    print("ratios (of the medians; [min - max] of the per-round ratios):")
    bd = ratios["b_over_d_paired"]
    print(
        f"  (b)/(d)      = {ratios['b_over_d']:7.1f}x   [{bd['min']:.1f} - {bd['max']:.1f}]"
        f"   goal >= {HIGHWAY_STEPS_GOAL_RATIO:.0f}x"
    )
    for b in VEC_SIZES:
        print(f"  (c)/20000    = {ratios[f'c{b}_over_20000']:7.2f}    at B = {b:<3}      goal >= 1")
    ba = ratios["b_over_a_paired"]
    print(
        f"  (b)/(a)      = {ratios['b_over_a']:7.3f}    [{ba['min']:.3f} - {ba['max']:.3f}]"
        f"   a world step costs {1 / ratios['b_over_a']:.0f}x the bare SUMO floor"
    )
    _traffic_ratio(cases, res, ratios)
    _traffic_ratio(cases, res, ratios, "traffic_floor_avs")
    print()
    print(
        "cost per agent-step [us], one world, every AV an agent: median [min - max], "
        "share of AVs racing, world step"
    )
    print((f"  {'AVs':>4}  " + "".join(f"{f'{k} SUMO cars':<40}" for k in SCALE_BG)).rstrip())
    scaling = {}
    for n in SCALE_AVS:
        cells = []
        for k in SCALE_BG:
            r = res[f"scale_{n}_{k}"]
            us = common.spread(x["elapsed_s"] / x["agent_steps"] * 1e6 for x in r)
            racing = float(np.mean([x["racing_fraction"] for x in r]))
            bg = float(np.mean([x["background_cars"] for x in r]))
            step_ms = cases[f"scale_{n}_{k}"]["us_per_step"]["median"] / 1000
            scaling[f"{n}_avs_{k}_cars"] = {
                "us_per_agent_step": us, "racing_fraction": racing, "background_cars": bg,
                "ms_per_world_step": step_ms,
            }  # fmt: skip
            cell = (
                f"{us['median']:6.0f} [{us['min']:.0f} - {us['max']:.0f}] "
                f"{100 * racing:3.0f}% {step_ms:5.2f} ms"
            )
            cells.append(f"{cell:<40}")
        print((f"  {n:>4}  " + "".join(cells)).rstrip())
    bgs = [v["background_cars"] for k, v in scaling.items() if not k.endswith("_0_cars")]
    print(f"  (background cars present: {min(bgs):.0f} - {max(bgs):.0f} on average per cell)")
    print()
    print(
        f"total {total_s:.0f} s (start-up {raw['setup_s']:.0f} s, measuring "
        f"{raw['measure_s']:.0f} s)"
    )
    return {
        "machine": machine,
        "settings": {"quick": args.quick, "reps": raw["reps"], "actions": args.actions,
                     "steps_per_rep": STEPS, "quick_index": 1 if args.quick else 0},
        "cases": cases, "stage4_profile_us_per_step": prof, "ratios": ratios,
        "scaling": scaling,
        "time_s": {"total": total_s, "setup": raw["setup_s"], "measure": raw["measure_s"]},
    }  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the table, optionally write JSON."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--quick", action="store_true", help="few short repetitions (< 60 s)")
    ap.add_argument("--json", type=Path, default=None, metavar="PATH", help="write numbers here")
    ap.add_argument("--reps", type=int, default=None, help="repetitions per case (override)")
    ap.add_argument("--actions", choices=("controller", "random"), default="controller",
                    help="agent actions: a cheap lane-keeping controller, or seeded random "
                         "(steer +-0.3, throttle 0..1)")  # fmt: skip
    args = ap.parse_args(argv)
    if args.reps is not None and args.reps < 1:
        ap.error("--reps must be >= 1")
    machine = common.machine_info()
    t0 = time.perf_counter()
    raw = run_all(args)
    doc = report(machine, raw, args, time.perf_counter() - t0)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(doc, indent=2))
        print(f"numbers written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
