"""``report.md``: every table and figure of a batch evaluation, the paper's numbers beside
ours, the settings and the commit. Tables also go to ``tables/<name>.csv`` and ``.md``,
figures to ``figures/<name>.png``."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from agents.report import ResultSet
from agents.report import paper as pub
from agents.report.conditions import (
    Contrast,
    label_contrasts,
    significance_table,
    stage_significance,
    summary_points,
    summary_table,
    sweep_points,
    sweep_table,
)
from agents.report.figures import summary_figure, sweep_figure
from agents.report.generalisation import PREFIX, generalisation_labels, generalisation_table
from agents.report.human_tables import mixed_significance, mixed_table, solo_human_tables
from agents.report.tables import Table, cooperated, lap_table, skill_of, stage_table
from agents.runs.results_io import atomic_write_text

PAPER_LABELS = (
    "stage1_blue_solo",
    "stage2_red_solo",
    "stage2_no_v2v",
    "stage3_one_way",
    "stage4_two_way",
    "solo_humans",
    "mixed_traffic",
)


@dataclass
class ReportInputs:
    """What the report says beyond the results: settings, notes and extra figures."""

    settings: list[tuple[str, str]] = field(default_factory=list)  # (what, value) rows
    notes: list[str] = field(default_factory=list)  # skipped cells, drivers used, ...
    trajectories_png: Path | None = None  # Figure 5, made by the reproduce command
    trajectories_note: str = ""
    training_png: Path | None = None  # Figure A.5
    training_note: str = ""


class _Writer:
    """Collects the Markdown and writes each table's CSV / Markdown beside it."""

    def __init__(self, out: Path):
        self.out = out
        self.parts: list[str] = []
        self.tables: list[str] = []
        self.figures: list[str] = []

    def text(self, s: str) -> None:
        self.parts.append(s.rstrip() + "\n")

    def table(self, t: Table) -> None:
        atomic_write_text(self.out / "tables" / f"{t.name}.csv", t.csv())
        atomic_write_text(self.out / "tables" / f"{t.name}.md", t.markdown())
        self.tables.append(t.name)
        self.text(t.markdown() + f"\n(CSV: [tables/{t.name}.csv](tables/{t.name}.csv))\n")

    def figure(self, png: Path, caption: str) -> None:
        rel = png.relative_to(self.out) if png.is_relative_to(self.out) else png
        self.figures.append(png.stem)
        self.text(f"![{caption}]({rel.as_posix()})\n\n*{caption}*\n")

    def try_figure(self, make: Callable[[Path], Path], name: str, caption: str) -> None:
        try:
            png = make(self.out / "figures" / f"{name}.png")
        except ValueError as err:
            self.text(f"*{caption}: not drawn ({err}).*\n")
            return
        self.figure(png, caption)


def _missing(rs: ResultSet, labels: Sequence[str]) -> list[str]:
    return [lb for lb in labels if not rs.has(lb)]


def _section_laps(w: _Writer, rs: ResultSet) -> None:
    w.text("## 1. A single AV on the track (paper Tables A.1 and A.2)\n")
    w.text(
        "The trained model alone in its lane, start position and obstacles moved per "
        "race (held-out layouts). The paper drove 10 laps each.\n"
    )
    for label, laps, ref in (
        ("stage1_blue_solo", pub.TABLE_A1_BLUE_LAPS_S, "Table A.1"),
        ("stage2_red_solo", pub.TABLE_A2_RED_LAPS_S, "Table A.2"),
    ):
        if rs.has(label):
            w.table(
                lap_table(
                    rs,
                    label,
                    paper_laps=laps,
                    paper_ref=ref,
                    name=f"table{ref.split()[1].replace('.', '')}_{label}",
                )
            )
        else:
            w.text(f"*`{label}` ({ref}): not evaluated.*\n")


def _section_stages(w: _Writer, rs: ResultSet) -> None:
    w.text("## 2. Two AVs: no V2V, one-way V2V, two-way V2V + caring (paper Table 3)\n")
    labels = ("stage2_no_v2v", "stage3_one_way", "stage4_two_way")
    if not any(rs.has(lb) for lb in labels):
        w.text("*No stage cell evaluated.*\n")
        return
    w.table(stage_table(rs, labels))
    w.table(stage_significance(rs))


def _section_humans(w: _Writer, rs: ResultSet, inp: ReportInputs) -> None:
    w.text(
        "## 3. Solo race: the AV against the human-driver population (paper Tables 2, A.3; "
        "Figure 5)\n"
    )
    if not rs.has("solo_humans"):
        w.text(
            "*`solo_humans` not evaluated (scenarios/solo_race_humans.toml missing or skipped).*\n"
        )
    else:
        w.text(
            "Each participant (a scripted human-driver model with its skill preset and "
            "its own parameters) drives alone in the right lane; its mean clean lap is "
            "compared with the blue AV's mean lap of `stage1_blue_solo`.\n"
        )
        a3, t2 = solo_human_tables(rs)
        w.table(a3)
        w.table(t2)
    if inp.trajectories_png is not None:
        w.figure(
            inp.trajectories_png,
            "Figure 5: AV (red) against the best human (blue), "
            "(a) through the turns, (b) through the obstacles. " + inp.trajectories_note,
        )
    else:
        w.text(f"*Figure 5 (trajectories): not drawn. {inp.trajectories_note}*\n")


def _section_mixed(w: _Writer, rs: ResultSet) -> None:
    w.text("## 4. Mixed traffic: the AV with each human participant (paper Table 4)\n")
    if not rs.has("mixed_traffic"):
        w.text(
            "*`mixed_traffic` not evaluated (scenarios/mixed_traffic.toml missing or skipped).*\n"
        )
        return
    w.table(mixed_table(rs))
    w.table(mixed_significance(rs))


def _section_summary(w: _Writer, rs: ResultSet) -> None:
    w.text("## 5. Summary of all experiments (paper Figure 6)\n")
    pts = summary_points(rs)
    w.try_figure(
        lambda p: summary_figure(pts, p),
        "figure6_summary",
        "Figure 6: safe share per experiment (green: crash-free laps / races or "
        "successful cooperation; red: the rest), 95 % Wilson intervals; hatched: "
        "the paper",
    )


def _section_training(w: _Writer, inp: ReportInputs) -> None:
    w.text("## 6. Training curves (paper Figure A.5)\n")
    if inp.training_png is not None:
        w.figure(
            inp.training_png,
            "Figure A.5: mean episode reward against PPO steps per "
            "stage (rolling mean), evaluations' crash-free share, and the reward terms "
            "per episode, stacked. " + inp.training_note,
        )
    else:
        w.text(
            f"*Not drawn: {inp.training_note or 'no training folder given (--training DIR)'}.*\n"
        )


def _section_beyond(w: _Writer, rs: ResultSet) -> None:
    w.text("## 7. Beyond the paper\n")
    if sweep_points(rs):
        w.text("### V2V latency x packet loss (two-way V2V + caring)\n")
        w.table(sweep_table(rs))
        w.try_figure(
            lambda p: sweep_figure(sweep_points(rs), p),
            "v2v_sweep",
            "Accident rate against V2V latency, one line per packet loss, 95 % Wilson bands",
        )
        lo = [p for p in sweep_points(rs) if p.latency_steps == 0 and p.loss_prob == 0.0]
        hi = max(sweep_points(rs), key=lambda p: (p.latency_steps, p.loss_prob))
        if lo and hi is not lo[0]:
            a = lo[0]
            w.table(
                significance_table(
                    [Contrast(a.label, a.accidents, a.races, hi.label, hi.accidents, hi.races)],
                    "accidents",
                    "v2v_sweep_significance",
                    "Ideal V2V against the worst impairment",
                )
            )
    if rs.has("caring_off"):
        w.text("### Caring on / off (models trained with and without the caring term)\n")
        w.text(_caring_weights(rs, ("stage4_two_way", "caring_off")))
        cs = label_contrasts(rs, [("stage4_two_way", "caring_off")], lambda r: r.accident)
        w.table(
            significance_table(
                cs, "accidents", "caring_significance", "Two-way V2V with caring against without"
            )
        )
    if rs.has("four_avs_two_pairs"):
        w.text("### Four AVs in two pairs\n")
        w.table(
            summary_table(
                rs,
                ["stage4_two_way", "four_avs_two_pairs"],
                "four_avs",
                "Four AVs in two pairs beside the paper's two",
            )
        )
    if rs.has("mixed_traffic_sumo"):
        w.text("### Mixed traffic among SUMO background cars\n")
        w.table(mixed_table(rs, "mixed_traffic_sumo", "table4_mixed_sumo"))
        if rs.has("mixed_traffic"):
            out = []
            for s in pub.SKILLS:
                a = [r for r in rs.get("mixed_traffic") if skill_of(r) == s]
                b = [r for r in rs.get("mixed_traffic_sumo") if skill_of(r) == s]
                if a and b:
                    out.append(
                        Contrast(
                            f"{s}, no traffic",
                            sum(map(cooperated, a)),
                            len(a),
                            f"{s}, SUMO traffic",
                            sum(map(cooperated, b)),
                            len(b),
                        )
                    )
            w.table(
                significance_table(
                    out,
                    "cooperation",
                    "mixed_sumo_significance",
                    "Does background traffic change cooperation?",
                )
            )
    if not any(rs.has(lb) for lb in rs.cells if lb not in PAPER_LABELS):
        w.text(
            "*No beyond-the-paper cell evaluated (`coopdrive reproduce` without `--paper-only`).*\n"
        )


def build_report(rs: ResultSet, out: Path, inp: ReportInputs | None = None) -> Path:
    """Write ``out/report.md`` (and its tables and figures); returns its path."""
    inp = inp or ReportInputs()
    out = Path(out)
    w = _Writer(out)
    w.text("# coopdrive: reproduction of *Cooperative AVs with sharing and caring V2V*\n")
    w.text(
        "Ours beside the paper's numbers. Every rate carries a 95 % Wilson interval "
        "[low, high] and its counts; two conditions are compared with a two-sided "
        "two-proportion z-test at alpha 0.05. How to read this report: "
        "docs/reproduce.md.\n"
    )
    w.text("## Settings\n")
    w.text(
        "| setting | value |\n|---|---|\n" + "\n".join(f"| {k} | {v} |" for k, v in inp.settings)
    )
    if inp.notes:
        w.text("\n".join(f"- {n}" for n in inp.notes) + "\n")
    missing = _missing(rs, PAPER_LABELS)
    if missing:
        w.text(f"Paper cells without results: {', '.join(f'`{m}`' for m in missing)}.\n")
    _section_laps(w, rs)
    _section_stages(w, rs)
    _section_humans(w, rs, inp)
    _section_mixed(w, rs)
    _section_summary(w, rs)
    _section_training(w, inp)
    beyond = [lb for lb in rs.labels() if lb not in PAPER_LABELS and not lb.startswith(PREFIX)]
    if beyond:
        _section_beyond(w, rs)
    if generalisation_labels(rs):
        w.text("## 8. Generalisation (test-set courses)\n")
        w.table(generalisation_table(rs))
    w.text("## Every condition evaluated\n")
    w.table(summary_table(rs))
    w.text("## Contents\n")
    w.text(
        "Tables: "
        + ", ".join(f"`{t}`" for t in w.tables)
        + ".\n\nFigures: "
        + (", ".join(f"`{f}`" for f in w.figures) or "none")
        + ".\n"
    )
    path = out / "report.md"
    atomic_write_text(path, "\n".join(w.parts))
    return path


def _caring_weights(rs: ResultSet, labels: Sequence[str]) -> str:
    """The caring reward weight in force in each cell (matrix.json), one line."""
    parts = [
        f"`{lb}` {rs.cells[lb].reward_weights['caring']:g}"
        for lb in labels
        if lb in rs.cells
    ]
    return "Caring weight in the races' scenarios: " + ", ".join(parts) + ".\n"
