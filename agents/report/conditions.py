"""Tables across conditions: significance of two conditions, the summary of all cells,
the V2V latency x packet-loss sweep, and the safe share per experiment behind the
summary figure (paper Figure 6)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from agents.report import Race, ResultSet
from agents.report import paper as pub
from agents.report.tables import (
    DASH,
    STAGE_PAIRS,
    Table,
    compare,
    cooperated,
    drivers_of,
    fmt_rate,
    fmt_s,
    mean_or_none,
    rate,
    skill_of,
    vehicles_of,
)


# -- significance of two conditions ------------------------------------------------------------
@dataclass(frozen=True)
class Contrast:
    """Two named samples of one yes/no outcome to compare, with the paper's counts."""

    name_a: str
    k_a: int
    n_a: int
    name_b: str
    k_b: int
    n_b: int
    paper: tuple[int, int, int, int] | None = None  # (k_a, n_a, k_b, n_b)


def significance_table(contrasts: Sequence[Contrast], outcome: str, name: str, title: str) -> Table:
    """Each contrast: both rates, the difference, the p-value and the verdict at 0.05; the
    same test on the paper's counts where it has them."""
    rows, csv_rows = [], []
    for c in contrasts:
        cmp = compare(c.k_a, c.n_a, c.k_b, c.n_b)
        paper = DASH
        pp = None
        if c.paper:
            pc = compare(*c.paper)
            pp = pc.p_value
            paper = f"{c.paper[0]}/{c.paper[1]} vs {c.paper[2]}/{c.paper[3]}: {pc.verdict()}"
        rows.append(
            [
                f"{c.name_a} vs {c.name_b}",
                fmt_rate(c.k_a, c.n_a),
                fmt_rate(c.k_b, c.n_b),
                f"{100 * cmp.difference:+.1f} pp",
                cmp.verdict(),
                paper,
            ]
        )
        csv_rows.append(
            [
                c.name_a,
                c.name_b,
                c.k_a,
                c.n_a,
                c.k_b,
                c.n_b,
                cmp.difference,
                cmp.p_value,
                int(cmp.significant),
                pp,
            ]
        )
    return Table(
        name,
        title,
        [
            "comparison",
            f"{outcome} A",
            f"{outcome} B",
            "difference",
            "ours (alpha 0.05)",
            "paper's counts, same test",
        ],
        rows,
        [
            "a",
            "b",
            "k_a",
            "n_a",
            "k_b",
            "n_b",
            "difference",
            "p_value",
            "significant",
            "paper_p_value",
        ],
        csv_rows,
        ["Two-sided pooled two-proportion z-test; 'significant' means p < 0.05."],
    )


def stage_significance(rs: ResultSet, pairs: Sequence[tuple[str, str]] = STAGE_PAIRS) -> Table:
    """Accident rate: no V2V vs one-way, one-way vs two-way (ours and the paper's counts)."""
    out = []
    for a, b in pairs:
        ra, rb = rs.get(a), rs.get(b)
        pa, pb = pub.TABLE_3.get(a), pub.TABLE_3.get(b)
        paper = (pa.crashed_laps, pa.races, pb.crashed_laps, pb.races) if pa and pb else None
        out.append(
            Contrast(
                pub.TABLE_3_TITLES.get(a, a),
                sum(r.accident for r in ra),
                len(ra),
                pub.TABLE_3_TITLES.get(b, b),
                sum(r.accident for r in rb),
                len(rb),
                paper,
            )
        )
    return significance_table(
        out,
        "accidents",
        "table3_significance",
        "Does V2V change the accident rate? (paper Table 3)",
    )


def label_contrasts(
    rs: ResultSet, pairs: Sequence[tuple[str, str]], event: Callable[[Race], bool]
) -> list[Contrast]:
    """Contrasts of `event` between pairs of cells (pairs with a missing cell are left out)."""
    out = []
    for a, b in pairs:
        ra, rb = rs.get(a), rs.get(b)
        if ra and rb:
            out.append(Contrast(a, sum(map(event, ra)), len(ra), b, sum(map(event, rb)), len(rb)))
    return out


# -- every condition at a glance ----------------------------------------------------------------
def summary_table(
    rs: ResultSet,
    labels: Sequence[str] | None = None,
    name: str = "all_conditions",
    title: str = "Every condition evaluated",
) -> Table:
    """One row per cell: races, failed races, accident rate (CI), per vehicle crashed laps,
    wins and mean lap, and who drove."""
    rows, csv_rows = [], []
    for lb in labels if labels is not None else rs.labels():
        races = rs.get(lb)
        if not races:
            continue
        n = len(races)
        acc = sum(r.accident for r in races)
        per = []
        for v in vehicles_of(races):
            recs = [x for r in races if (x := r.record(v))]
            ts = [float(x["lap_time_s"]) for x in recs if x.get("lap_time_s") is not None]
            crashed = sum(int(x["crashes"]) > 0 for x in recs)
            wins = sum(r.winner == v for r in races)
            per.append(f"{v}: crashed {crashed}, wins {wins}, lap {fmt_s(mean_or_none(ts))}")
            csv_rows.append([lb, v, n, acc, crashed, wins, mean_or_none(ts)])
        rows.append(
            [
                f"`{lb}`",
                str(n),
                str(rs.failed.get(lb, 0)),
                fmt_rate(acc, n),
                "; ".join(per),
                drivers_of(races),
            ]
        )
    return Table(
        name,
        title,
        ["cell", "races", "failed", "accidents", "per vehicle", "drivers"],
        rows,
        ["cell", "vehicle", "races", "accident_races", "crashed_laps", "wins", "mean_lap_time_s"],
        csv_rows,
        ["'failed' races could not be run (see results.jsonl); they are not counted."],
    )


# -- V2V latency x packet-loss sweep ------------------------------------------------------------
SWEEP_PREFIX = "v2v_sweep_"


@dataclass(frozen=True)
class SweepPoint:
    """One sweep cell: V2V latency [control steps], loss probability and its accidents."""

    label: str
    latency_steps: int
    loss_prob: float
    accidents: int
    races: int
    step_length_s: float  # one control step [s]


def sweep_points(rs: ResultSet, prefix: str = SWEEP_PREFIX) -> list[SweepPoint]:
    """The sweep cells (label starting with `prefix`), with the latency, loss and step
    length in force in each (matrix.json), sorted by (loss, latency)."""
    out = []
    for lb, cell in rs.cells.items():
        races = rs.get(lb)
        if not lb.startswith(prefix) or not races:
            continue
        out.append(
            SweepPoint(
                lb,
                int(cell.v2v["latency_steps"]),
                float(cell.v2v["loss_prob"]),
                sum(r.accident for r in races),
                len(races),
                cell.step_length_s,
            )
        )
    return sorted(out, key=lambda p: (p.loss_prob, p.latency_steps))


def _steps_s(points: Sequence[SweepPoint]) -> str:
    """The control step of the sweep cells, e.g. '0.1 s' (each length if they differ)."""
    return " / ".join(f"{dt:g} s" for dt in sorted({p.step_length_s for p in points})) or "-"


def sweep_table(rs: ResultSet, prefix: str = SWEEP_PREFIX) -> Table:
    """Accident rate (CI) per latency (rows) and packet loss (columns)."""
    pts = sweep_points(rs, prefix)
    losses = sorted({p.loss_prob for p in pts})
    lats = sorted({p.latency_steps for p in pts})
    at = {(p.latency_steps, p.loss_prob): p for p in pts}
    rows = []
    for lat in lats:
        row = [f"{lat} steps"]
        for loss in losses:
            p = at.get((lat, loss))
            row.append(fmt_rate(p.accidents, p.races) if p else DASH)
        rows.append(row)
    csv_rows = []
    for p in pts:
        r, lo, hi = rate(p.accidents, p.races)
        csv_rows.append([p.label, p.latency_steps, p.loss_prob, p.accidents, p.races, r, lo, hi])
    return Table(
        "v2v_sweep",
        "Accident rate under V2V latency and packet loss (ours)",
        ["latency", *(f"loss {100 * x:.0f} %" for x in losses)],
        rows,
        ["cell", "latency_steps", "loss_prob", "accidents", "races", "rate", "ci_low", "ci_high"],
        csv_rows,
        [f"One control step is {_steps_s(pts)}. Losses are independent per link and step."],
    )


# -- Figure 6 data: safe share of every experiment ----------------------------------------------
@dataclass(frozen=True)
class SafePoint:
    """A bar of the summary figure: safe outcomes k of n, and the paper's share."""

    key: str
    title: str
    safe: int
    n: int
    paper: float | None


def summary_points(
    rs: ResultSet,
    mixed_labels: Sequence[str] = ("mixed_traffic",),
    sweep_prefix: str = SWEEP_PREFIX,
) -> list[SafePoint]:
    """Safe share per experiment: crash-free laps (solo), crash-free races (two or more
    AVs), successful cooperation per skill (mixed traffic); the paper's beside."""
    out = []
    for lb in rs.labels():
        races = rs.get(lb)
        if lb.startswith(sweep_prefix) or lb == "solo_humans":
            continue
        if lb in mixed_labels or any(r.participant for r in races):
            for s in [x for x in pub.SKILLS if any(skill_of(r) == x for r in races)]:
                grp = [r for r in races if skill_of(r) == s]
                paper = pub.FIGURE_6_SAFE.get(f"mixed_{s}") if lb == "mixed_traffic" else None
                out.append(
                    SafePoint(
                        f"{lb}_{s}",
                        f"{lb.replace('_', ' ')}\n{s}",
                        sum(map(cooperated, grp)),
                        len(grp),
                        paper,
                    )
                )
            continue
        title = pub.TITLES.get(lb, lb).replace(": ", "\n")
        out.append(
            SafePoint(
                lb, title, sum(not r.accident for r in races), len(races), pub.FIGURE_6_SAFE.get(lb)
            )
        )
    return out
