"""The human-driver tables: the solo race (paper Tables A.3 and 2) and mixed traffic
(Table 4), ours beside the paper's, with 95 % Wilson intervals."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from agents.report import Race, ResultSet
from agents.report import paper as pub
from agents.report.conditions import Contrast, significance_table
from agents.report.tables import (
    DASH,
    Table,
    clean,
    cooperated,
    drivers_of,
    fmt_pct,
    fmt_rate,
    fmt_s,
    human_record,
    rate,
    skill_of,
)


def av_mean_lap(rs: ResultSet, av_label: str) -> tuple[float | None, int]:
    """Mean clean lap [s] of the AV of the solo cell `av_label`, and the laps it used."""
    times = []
    for r in rs.get(av_label):
        rec = next((x for x in r.records if x.get("kind", "av") == "av"), None)
        if clean(rec):
            times.append(float(rec["lap_time_s"]))  # type: ignore[index]
    return (sum(times) / len(times) if times else None), len(times)


@dataclass(frozen=True)
class ParticipantResult:
    """A participant's solo laps: skill, laps, clean laps and their mean / best time."""

    number: int
    skill: str
    laps: int
    clean_laps: int
    mean_clean_s: float | None
    best_clean_s: float | None
    best_race: Race | None  # the race of the best clean lap

    def beats(self, av_mean_s: float | None) -> bool:
        """The human wins when its mean clean lap is below the AV's mean lap."""
        if self.mean_clean_s is None:
            return False
        return av_mean_s is None or self.mean_clean_s < av_mean_s


def participant_results(races: Sequence[Race]) -> list[ParticipantResult]:
    """Per participant (by number), from the races of a population cell."""
    groups: dict[int, list[tuple[Race, dict[str, Any]]]] = {}
    skills: dict[int, str] = {}
    for r in races:
        rec = human_record(r)
        if rec is None:
            continue
        num = int(rec.get("participant") or r.participant or 0)
        skills[num] = str(rec.get("skill") or r.skill)
        groups.setdefault(num, []).append((r, rec))
    out = []
    for num in sorted(groups):
        laps = groups[num]
        good = [(r, float(rec["lap_time_s"])) for r, rec in laps if clean(rec)]
        best = min(good, key=lambda g: g[1]) if good else None
        out.append(
            ParticipantResult(
                number=num,
                skill=skills[num],
                laps=len(laps),
                clean_laps=len(good),
                mean_clean_s=sum(t for _, t in good) / len(good) if good else None,
                best_clean_s=best[1] if best else None,
                best_race=best[0] if best else None,
            )
        )
    return out


def best_participant(rs: ResultSet, label: str) -> ParticipantResult | None:
    """The fastest participant (lowest mean clean lap) who has a clean lap."""
    ps = [p for p in participant_results(rs.get(label)) if p.mean_clean_s is not None]
    return min(ps, key=lambda p: p.mean_clean_s) if ps else None  # type: ignore[arg-type,return-value]


def solo_human_tables(
    rs: ResultSet, label: str = "solo_humans", av_label: str = "stage1_blue_solo"
) -> tuple[Table, Table]:
    """Table A.3 (per participant: skill, mean lap, winner against the AV's mean lap) and
    Table 2 (wins per skill level), ours beside the paper's."""
    parts = participant_results(rs.get(label))
    av_mean, av_laps = av_mean_lap(rs, av_label)
    paper = {p.number: p for p in pub.TABLE_A3}
    rows, csv_rows = [], []
    for p in parts:
        winner = "human" if p.beats(av_mean) else "model"
        pp = paper.get(p.number)
        rows.append(
            [
                f"participant {p.number}",
                p.skill,
                f"{p.clean_laps}/{p.laps}",
                fmt_s(p.mean_clean_s) if p.mean_clean_s is not None else "N/A",
                fmt_s(p.best_clean_s),
                winner,
                pp.skill if pp else DASH,
                (fmt_s(pp.mean_lap_s) if pp.mean_lap_s is not None else "N/A") if pp else DASH,
                pp.winner if pp else DASH,
            ]
        )
        csv_rows.append(
            [
                p.number,
                p.skill,
                p.laps,
                p.clean_laps,
                p.mean_clean_s,
                p.best_clean_s,
                winner,
                pp.skill if pp else None,
                pp.mean_lap_s if pp else None,
                pp.winner if pp else None,
            ]
        )
    notes = [
        f"AV mean lap {fmt_s(av_mean)} over {av_laps} clean laps of `{av_label}` (paper: "
        f"{pub.AV_MEAN_LAP_S:.2f} s). A participant's time is the mean of its clean laps "
        "(finished without a crash); with none it is N/A and the model wins, as for the "
        "paper's participant 11.",
        f"drivers: {drivers_of(rs.get(label))}",
    ]
    a3 = Table(
        "tableA3_solo_humans",
        "Solo race, per participant (paper Table A.3)",
        [
            "participant",
            "skill",
            "clean laps",
            "mean lap",
            "best lap",
            "winner",
            "paper skill",
            "paper mean lap",
            "paper winner",
        ],
        rows,
        [
            "participant",
            "skill",
            "laps",
            "clean_laps",
            "mean_clean_lap_s",
            "best_clean_lap_s",
            "winner",
            "paper_skill",
            "paper_mean_lap_s",
            "paper_winner",
        ],
        csv_rows,
        notes,
    )
    return a3, skill_wins_table(rs, label, parts, av_mean)


def _paper_counts(table: dict[str, tuple[int, int]], skill: str) -> tuple[int, int]:
    """The paper's (count, successes) of one skill level, summed over all for "all";
    (0, 0) for a level the paper does not have."""
    if skill == "all":
        return sum(v[0] for v in table.values()), sum(v[1] for v in table.values())
    return table.get(skill, (0, 0))


def skill_wins_table(
    rs: ResultSet, label: str, parts: list[ParticipantResult], av_mean: float | None
) -> Table:
    """Table 2: per skill level the participants whose mean clean lap beats the AV's mean
    lap, and the single clean laps that do, beside the paper's wins."""
    rows2, csv2 = [], []
    skills = [s for s in pub.SKILLS if any(p.skill == s for p in parts)]
    skills += sorted({p.skill for p in parts} - set(skills))
    for s in [*skills, "all"]:
        group = [p for p in parts if s in ("all", p.skill)]
        n = len(group)
        hw = sum(p.beats(av_mean) for p in group)
        laps = [
            (r, h)
            for r in rs.get(label)
            if (h := human_record(r)) and (s == "all" or h.get("skill") == s)
        ]
        fast = sum(
            clean(h) and av_mean is not None and float(h["lap_time_s"]) < av_mean for _, h in laps
        )
        pn, phw = _paper_counts(pub.TABLE_2, s)
        paper_h = f"{phw} ({fmt_pct(phw / pn)})" if pn else DASH
        paper_a = f"{pn - phw} ({fmt_pct((pn - phw) / pn)})" if pn else DASH
        rows2.append(
            [
                f"{s} ({n})",
                fmt_rate(hw, n),
                fmt_rate(n - hw, n),
                fmt_rate(fast, len(laps)),
                paper_h,
                paper_a,
            ]
        )
        p, lo, hi = rate(n - hw, n)
        csv2.append([s, n, hw, n - hw, p, lo, hi, fast, len(laps), pn or None, phw if pn else None])
    t2 = Table(
        "table2_solo_humans",
        "Solo race, wins per skill level (paper Table 2)",
        [
            "playing level",
            "human wins",
            "AV wins",
            "human laps faster than the AV mean",
            "paper human wins",
            "paper AV wins",
        ],
        rows2,
        [
            "skill",
            "participants",
            "human_wins",
            "av_wins",
            "av_win_rate",
            "ci_low",
            "ci_high",
            "human_laps_faster",
            "human_laps",
            "paper_participants",
            "paper_human_wins",
        ],
        csv2,
        [
            f"Paper: the AV beats {pub.TABLE_2_AV_BEATS[0]} of {pub.TABLE_2_AV_BEATS[1]}. "
            "'Laps faster' counts single clean laps below the AV's mean lap (more "
            "samples than one verdict per participant)."
        ],
    )
    return t2


def mixed_table(rs: ResultSet, label: str = "mixed_traffic", name: str = "table4_mixed") -> Table:
    """Table 4: successful / failed cooperation per skill level, with who crashed."""
    races = rs.get(label)
    skills = [s for s in pub.SKILLS if any(skill_of(r) == s for r in races)]
    skills += sorted({skill_of(r) for r in races} - set(skills))
    rows, csv_rows = [], []
    for s in [*skills, "all"]:
        group = [r for r in races if s in ("all", skill_of(r))]
        n = len(group)
        ok = sum(cooperated(r) for r in group)
        human_crash = av_crash = 0
        for r in group:
            h = human_record(r)
            human_crash += bool(h and int(h["crashes"]))
            av_crash += any(int(x["crashes"]) for x in r.records if x is not h)
        pn, pk = _paper_counts(pub.TABLE_4, s)
        rows.append(
            [
                f"{s}",
                fmt_rate(ok, n),
                fmt_rate(n - ok, n),
                f"{human_crash}",
                f"{av_crash}",
                f"{pk} laps ({fmt_pct(pk / pn)})" if pn else DASH,
                f"{pn - pk} laps ({fmt_pct((pn - pk) / pn)})" if pn else DASH,
            ]
        )
        p, lo, hi = rate(ok, n)
        csv_rows.append(
            [s, n, ok, n - ok, p, lo, hi, human_crash, av_crash, pn or None, pk if pn else None]
        )
    return Table(
        name,
        f"Mixed traffic, cooperation per skill level: {label} (paper Table 4)",
        [
            "playing level",
            "successful cooperation",
            "failed cooperation",
            "laps the human crashed",
            "laps the AV crashed",
            "paper successful",
            "paper failed",
        ],
        rows,
        [
            "skill",
            "laps",
            "successful",
            "failed",
            "success_rate",
            "ci_low",
            "ci_high",
            "human_crashed",
            "av_crashed",
            "paper_laps",
            "paper_successful",
        ],
        csv_rows,
        [
            "Successful cooperation: a lap (race) in which neither vehicle crashed and both "
            "finished; failed otherwise.",
            f"drivers: {drivers_of(races)}",
        ],
    )


def mixed_significance(rs: ResultSet, label: str = "mixed_traffic") -> Table:
    """Cooperation rate between skill levels (pro vs intermediate, intermediate vs
    beginner, pro vs beginner), ours and on the paper's counts."""
    races = rs.get(label)
    by = {s: [r for r in races if skill_of(r) == s] for s in pub.SKILLS}
    out = []
    for a, b in (("pro", "intermediate"), ("intermediate", "beginner"), ("pro", "beginner")):
        ra, rb = by[a], by[b]
        pa, pb = pub.TABLE_4[a], pub.TABLE_4[b]
        out.append(
            Contrast(
                a,
                sum(map(cooperated, ra)),
                len(ra),
                b,
                sum(map(cooperated, rb)),
                len(rb),
                (pa[1], pa[0], pb[1], pb[0]),
            )
        )
    return significance_table(
        out, "cooperation", "table4_significance", "Does skill change cooperation? (paper Table 4)"
    )
