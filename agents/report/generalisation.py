"""The generalisation table (scenarios/matrices/generalisation.toml, issue 12): the
shipped models on the track zoo's test courses with boxes anywhere, staggered starts, four
AVs, SUMO traffic and every human preset. Cells are those whose label starts ``gen_``."""

from __future__ import annotations

from agents.report import ResultSet
from agents.report.human_tables import cooperated
from agents.report.tables import Table, clean, fmt_rate

PREFIX = "gen_"
DIST = "_dist"  # the same condition with the zoo-trained models (dist_stage*), same goal
GOALS = {  # the goals (accidents unless said), shown beside ours
    "gen_courses_two_way": "<= 5 %",
    "gen_boxes_anywhere": "<= 5 %",
    "gen_four_avs": "<= 10 %",
    "gen_sumo_traffic": "<= 10 %",
    "gen_humans": "cooperation >= 88 / 65 / 60 % (pro / intermediate / beginner)",
}


def generalisation_labels(rs: ResultSet) -> list[str]:
    """The generalisation cells evaluated, in result order."""
    return [lb for lb in rs.labels() if lb.startswith(PREFIX) and rs.get(lb)]


def generalisation_table(rs: ResultSet) -> Table:
    """One row per cell: races, accidents [CI], the AVs' laps finished and crash-free, and
    successful cooperation (every vehicle clean) for the cells with humans."""
    rows, csv_rows = [], []
    for lb in generalisation_labels(rs):
        races = rs.get(lb)
        n = len(races)
        acc = sum(r.accident for r in races)
        av = [x for r in races for x in r.records if x.get("kind") == "av"]
        done = sum(bool(x.get("finished")) for x in av)
        ok = sum(clean(x) for x in av)
        humans = any(x.get("kind") == "human" for r in races for x in r.records)
        coop = sum(map(cooperated, races))
        rows.append([f"`{lb}`", str(n), fmt_rate(acc, n), fmt_rate(done, len(av)),
                     fmt_rate(ok, len(av)), fmt_rate(coop, n) if humans else "-",
                     GOALS.get(lb.removesuffix(DIST), "-")])  # fmt: skip
        csv_rows.append([lb, n, acc, len(av), done, ok, coop if humans else None])
    return Table(
        "generalisation",
        "Generalisation: the shipped models on the track zoo's test courses",
        [
            "condition",
            "races",
            "accidents [95 % CI]",
            "AV laps finished",
            "AV laps crash-free",
            "cooperation",
            "goal (issue 12)",
        ],
        rows,
        ["label", "races", "accidents", "av_laps", "av_finished", "av_crash_free", "cooperated"],
        csv_rows,
        notes=[
            "Courses: sumo_net/track_zoo/test.toml, one drawn per race from the race's seed; "
            "these courses never train or select weights.",
            "A race is an accident if any vehicle crashed; cooperation: every vehicle finished "
            "without a crash.",
        ],
    )
