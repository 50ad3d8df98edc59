"""The paper's tables from a `ResultSet`, ours beside the paper's, as Markdown and CSV.

Every rate carries a 95 % Wilson interval (`agents.runs.stats.wilson_interval`); comparisons
of two conditions use the pooled two-proportion z-test (`two_proportion_p_value`) at
alpha 0.05. A "lap" is one race of one vehicle; a race with any crash is an accident.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from agents.report import Race, ResultSet
from agents.report import paper as pub
from agents.runs.stats import two_proportion_p_value, wilson_interval

ALPHA = 0.05
STAGE_LABELS = ("stage2_no_v2v", "stage3_one_way", "stage4_two_way")
STAGE_PAIRS = (("stage2_no_v2v", "stage3_one_way"), ("stage3_one_way", "stage4_two_way"))
DASH = "-"


@dataclass
class Table:
    """A titled table in two renderings: Markdown (merged cells) and CSV (one value a cell)."""

    name: str  # file stem, e.g. "table3_stages"
    title: str
    headers: list[str]
    rows: list[list[str]]
    csv_headers: list[str]
    csv_rows: list[list[Any]]
    notes: list[str] = field(default_factory=list)

    def markdown(self) -> str:
        """A GitHub Markdown table under a bold title, notes below."""
        out = [f"**{self.title}**", ""]
        out.append("| " + " | ".join(self.headers) + " |")
        out.append("|" + "|".join("---" for _ in self.headers) + "|")
        out += ["| " + " | ".join(str(c) for c in row) + " |" for row in self.rows]
        if self.notes:
            out.append("")
            out += [f"- {n}" for n in self.notes]
        return "\n".join(out) + "\n"

    def csv(self) -> str:
        """CSV text with a header row; floats with 4 decimals, None as empty."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.csv_headers)
        for row in self.csv_rows:
            w.writerow(
                ["" if v is None else f"{v:.4f}" if isinstance(v, float) else v for v in row]
            )
        return buf.getvalue()


# -- formatting and statistics ---------------------------------------------------------------
def rate(k: int, n: int) -> tuple[float, float, float]:
    """(k/n, Wilson 95 % low, high); (0, 0, 1) for n = 0."""
    lo, hi = wilson_interval(k, n)
    return (k / n if n else 0.0), lo, hi


def fmt_rate(k: int, n: int) -> str:
    """'65.0 % [43.3, 81.9] (13/20)': the rate, its 95 % Wilson interval and the counts."""
    if n == 0:
        return "no data"
    p, lo, hi = rate(k, n)
    return f"{100 * p:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}] ({k}/{n})"


def fmt_pct(p: float | None) -> str:
    """A paper percentage ('65 %'), or '-' when the paper gives none."""
    return DASH if p is None else f"{100 * p:.0f} %"


def fmt_s(x: float | None) -> str:
    """Seconds with 2 decimals, or '-'."""
    return DASH if x is None else f"{x:.2f} s"


@dataclass(frozen=True)
class Comparison:
    """A two-proportion test of k1/n1 against k2/n2 at `alpha`."""

    k1: int
    n1: int
    k2: int
    n2: int
    p_value: float
    alpha: float = ALPHA

    @property
    def significant(self) -> bool:
        """True when p < alpha (and both samples exist)."""
        return self.n1 > 0 and self.n2 > 0 and self.p_value < self.alpha

    @property
    def difference(self) -> float:
        """k1/n1 - k2/n2 (0 without data)."""
        if not self.n1 or not self.n2:
            return 0.0
        return self.k1 / self.n1 - self.k2 / self.n2

    def verdict(self) -> str:
        """'significant (p = 0.004)' or 'not significant (p = 0.31)'."""
        word = "significant" if self.significant else "not significant"
        return f"{word} (p = {self.p_value:.3g})"


def compare(k1: int, n1: int, k2: int, n2: int, alpha: float = ALPHA) -> Comparison:
    """Test whether two rates differ (pooled two-sided z-test)."""
    return Comparison(k1, n1, k2, n2, two_proportion_p_value(k1, n1, k2, n2), alpha)


def vehicles_of(races: Sequence[Race]) -> list[str]:
    """Vehicle names in record order, over all races (first seen first)."""
    out: list[str] = []
    for r in races:
        for rec in r.records:
            if rec["vehicle"] not in out:
                out.append(rec["vehicle"])
    return out


def drivers_of(races: Sequence[Race]) -> str:
    """'blue: policy, red: lane_keeping' - who drove, read from the records."""
    seen: dict[str, set[str]] = {}
    for r in races:
        for rec in r.records:
            seen.setdefault(rec["vehicle"], set()).add(str(rec.get("driver", "?")))
    return ", ".join(f"{v}: {'/'.join(sorted(d))}" for v, d in seen.items())


def clean(rec: dict[str, Any] | None) -> bool:
    """A finished lap without a crash."""
    return bool(rec and rec.get("finished") and int(rec.get("crashes", 0)) == 0)


def mean_or_none(xs: Sequence[float]) -> float | None:
    """The mean, or None for no values."""
    return sum(xs) / len(xs) if xs else None


# -- Tables A.1 / A.2: per-lap results of a solo AV ------------------------------------------
def lap_table(
    rs: ResultSet,
    label: str,
    *,
    vehicle: str | None = None,
    paper_laps: Sequence[float] = (),
    paper_ref: str = "",
    first: int = 10,
    name: str = "",
) -> Table:
    """Lap no., lap time and crash of one vehicle: the first `first` laps in (seed, race)
    order beside the paper's, then mean / min / max lap and the crashed laps (CSV: all)."""
    races = rs.get(label)
    vehicle = vehicle or (vehicles_of(races) or ["?"])[0]
    recs = [r.record(vehicle) for r in races]
    recs = [x for x in recs if x is not None]
    rows, csv_rows = [], []
    for i, rec in enumerate(recs, start=1):
        t = rec.get("lap_time_s")
        crash = _crash_text(rec)
        pl = paper_laps[i - 1] if i <= len(paper_laps) else None
        pc = "no" if pl is not None else DASH
        race_no = rec.get("race")  # 0-based index in results.jsonl, 1-based for people
        race_no = race_no + 1 if isinstance(race_no, int) else race_no
        csv_rows.append([str(i), rec.get("seed"), race_no, t, int(rec["crashes"]), pl])
        if i <= first:
            rows.append([f"lap {i}", fmt_s(t) if t is not None else "DNF", crash, fmt_s(pl), pc])
    times = [float(x["lap_time_s"]) for x in recs if x.get("lap_time_s") is not None]
    crashed = sum(int(x["crashes"]) > 0 for x in recs)
    pm = mean_or_none(list(paper_laps))
    pmin, pmax = (min(paper_laps), max(paper_laps)) if paper_laps else (None, None)
    summary = [
        ("mean lap", mean_or_none(times), pm),
        ("min lap", min(times) if times else None, pmin),
        ("max lap", max(times) if times else None, pmax),
    ]
    for what, ours, theirs in summary:
        rows.append([f"**{what}**", fmt_s(ours), "", fmt_s(theirs), ""])
        csv_rows.append([what, None, None, ours, None, theirs])
    n = len(recs)
    rows.append(
        [
            "**crashed laps**",
            fmt_rate(crashed, n),
            "",
            f"0/{len(paper_laps)}" if paper_laps else DASH,
            "",
        ]
    )
    lo, hi = wilson_interval(crashed, n)
    csv_rows.append(["crashed_laps", crashed, n, lo, hi, 0 if paper_laps else None])
    shown = min(first, n)
    notes = [
        f"{n} laps of `{vehicle}` (cell `{label}`; drivers {drivers_of(races)}); the first "
        f"{shown} shown, the summary over all finished laps (restarts included)."
    ]
    if paper_ref:
        notes.append(f"paper: {paper_ref}, 10 laps, no crash.")
    return Table(
        name=name or f"laps_{label}",
        title=f"Per-lap results: {label} ({vehicle})"
        + (f" - paper {paper_ref}" if paper_ref else ""),
        headers=["lap no.", "lap time", "crash", "paper lap time", "paper crash"],
        rows=rows,
        csv_headers=["lap", "seed", "race", "lap_time_s", "crashes", "paper_lap_time_s"],
        csv_rows=csv_rows,
        notes=notes,
    )


def _crash_text(rec: dict[str, Any]) -> str:
    if int(rec.get("crashes", 0)) == 0:
        return "no"
    causes = [
        f"{k.split('_')[1]} {rec[k]}"
        for k in ("crash_border", "crash_obstacle", "crash_vehicle")
        if int(rec.get(k, 0))
    ]
    return f"yes ({', '.join(causes)})" if causes else "yes"


# -- Table 3: stage statistics ---------------------------------------------------------------
def _stage_metrics(races: Sequence[Race], vehicles: Sequence[str]) -> list[tuple[str, int, int]]:
    """(metric, count, n) of one condition."""
    n = len(races)
    acc = sum(r.accident for r in races)
    safe = [r for r in races if not r.accident]
    out = [
        ("crashed laps (races with a crash)", acc, n),
        ("accident %", acc, n),
        ("safe driving %", n - acc, n),
    ]
    for v in vehicles:
        out.append((f"{v} win % (all races)", sum(r.winner == v for r in races), n))
    for v in vehicles:
        out.append((f"{v} win % (crash-free races)", sum(r.winner == v for r in safe), len(safe)))
    for v in vehicles:
        out.append((f"{v} crashed laps", sum(r.crashed(v) for r in races), n))
    vv = sum(any(int(x.get("crash_vehicle", 0)) for x in r.records) for r in races)
    out.append(("races with a vehicle-vehicle crash", vv, n))
    return out


def _paper_stage(label: str, metric: str) -> str:
    st = pub.TABLE_3.get(label)
    if st is None:
        return DASH
    return {
        "crashed laps (races with a crash)": f"{st.crashed_laps}/{st.races}",
        "accident %": fmt_pct(st.accident),
        "safe driving %": fmt_pct(st.safe),
        "blue win % (crash-free races)": fmt_pct(st.blue_win),
        "red win % (crash-free races)": fmt_pct(st.red_win),
    }.get(metric, DASH)


def stage_table(
    rs: ResultSet, labels: Sequence[str] = STAGE_LABELS, vehicles: Sequence[str] = ("blue", "red")
) -> Table:
    """Table 3: per condition crashed laps, accident %, safe %, win % per vehicle (with
    95 % CIs), mean lap per vehicle, ours beside the paper's."""
    present = [lb for lb in labels if rs.has(lb)]
    headers = ["metric"]
    for lb in present:
        headers += [pub.TABLE_3_TITLES.get(lb, lb), "paper"]
    per = {lb: _stage_metrics(rs.get(lb), vehicles) for lb in present}
    rows: list[list[str]] = []
    csv_rows: list[list[Any]] = []
    metrics = [m for m, _, _ in per[present[0]]] if present else []
    for i, metric in enumerate(metrics):
        row = [metric]
        for lb in present:
            _, k, n = per[lb][i]
            cell = f"{k}/{n}" if metric.startswith("crashed laps (") else fmt_rate(k, n)
            row += [cell, _paper_stage(lb, metric)]
            p, lo, hi = rate(k, n)
            csv_rows.append([lb, metric, k, n, p, lo, hi, _paper_stage(lb, metric)])
        rows.append(row)
    for v in vehicles:
        row = [f"{v} mean lap (finished laps)"]
        for lb in present:
            ts = [
                float(x["lap_time_s"])
                for r in rs.get(lb)
                if (x := r.record(v)) and x.get("lap_time_s") is not None
            ]
            row += [fmt_s(mean_or_none(ts)), DASH]
            csv_rows.append(
                [lb, f"{v} mean lap s", len(ts), None, mean_or_none(ts), None, None, ""]
            )
        rows.append(row)
    closes = {
        lb: [r.metrics["close_calls"] for r in rs.get(lb) if "close_calls" in r.metrics]
        for lb in present
    }
    if any(closes.values()):
        row = ["close calls per race (TTC < 1.5 s)"]
        for lb in present:
            row += [f"{mean_or_none(closes[lb]):.2f}" if closes[lb] else DASH, DASH]
        rows.append(row)
    paper_races = ", ".join(
        f"{pub.TABLE_3_TITLES[lb]}: {pub.TABLE_3[lb].races}" for lb in present if lb in pub.TABLE_3
    )
    notes = [
        "Rates: ours with the 95 % Wilson interval and the counts. A crashed lap is a race "
        "with any crash (the paper's 13 crashed laps = 65 % of 20 races).",
        "The paper's win percentages add up only as shares of the crash-free races "
        "(stage 2: 1/7 = 14 %, 6/7 = 86 %), so they stand beside those rows.",
        f"Paper races: {paper_races}.",
    ]
    notes += [f"`{lb}` drivers: {drivers_of(rs.get(lb))}" for lb in present]
    missing = [lb for lb in labels if lb not in present]
    if missing:
        notes.append(f"not evaluated: {', '.join(missing)}")
    return Table(
        "table3_stages",
        "Stage statistics (paper Table 3)",
        headers,
        rows,
        ["condition", "metric", "count", "n", "value", "ci_low", "ci_high", "paper"],
        csv_rows,
        notes,
    )


def human_record(race: Race) -> dict[str, Any] | None:
    """The participant's record: the one with a participant number, else a human kind."""
    for rec in race.records:
        if int(rec.get("participant") or 0) > 0:
            return rec
    for rec in race.records:
        if rec.get("kind") == "human":
            return rec
    return None



def skill_of(race: Race) -> str:
    """The participant's preset of a race ('' without a participant)."""
    if race.skill:
        return race.skill
    h = human_record(race)
    return str(h.get("skill") or "") if h else ""



def cooperated(race: Race) -> bool:
    """Successful cooperation: nobody crashed and every vehicle finished."""
    return all(clean(rec) for rec in race.records)
