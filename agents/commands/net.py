"""`coopdrive net generate|import-osm|zoo`: make SUMO courses and their scenario files."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from agents.commands.options import SubParsers, command
from cosim.errors import ConfigError, NetworkError

CLI = "command line"


NET_HELP = "make courses: generate seeded ones, import OSM, build the track zoo"
NET_DESCRIPTION = """Make SUMO networks that coopdrive can drive, each with a scenario file that
`coopdrive check` accepts. See docs/tracks.md."""
GEN_HELP = "a seeded procedural two-lane loop (same seed, same .net.xml byte for byte)"
GEN_DESCRIPTION = """Draw a closed two-lane urban loop from SEED (straights, arcs either way
down to --min-radius-m at the lane centre, hairpins, chicanes, S-bends, angular polyline corners
like OSM's), write course.{nod,edg,typ}.xml, build course.net.xml with netconvert and write
scenario.toml (two lane_keeping cars, random boxes)."""
GEN_EPILOG = (
    "Example: coopdrive net generate --seed 7 --out courses/seed7 && coopdrive check "
    "courses/seed7/scenario.toml"
)
OSM_HELP = "an OSM extract as a network + scenario on its longest two-lane route"
OSM_DESCRIPTION = """Build FILE.osm with netconvert's OSM import (docs/tracks.md lists the
options), pick the longest route of edges with two lanes in one direction (or the --route edges)
and write <name>.net.xml and scenario.toml into --out."""
OSM_EPILOG = "Example: coopdrive net import-osm town.osm --out courses/town"
ZOO_HELP = "list or build the track zoo's training or test set"
ZOO_DESCRIPTION = """The track zoo: committed seeds of generated courses
(sumo_net/track_zoo/train.toml, test.toml), built on demand into the cache. Prints one line per
course."""
ZOO_EPILOG = "Example: coopdrive net zoo test --build"


def add_parser(sub: SubParsers) -> argparse.ArgumentParser:
    """Register `net` and its subcommands (light: nothing heavy imported here)."""
    net = command(sub, "net", help=NET_HELP, description=NET_DESCRIPTION)
    nsub = net.add_subparsers(dest="SUBCOMMAND", metavar="SUBCOMMAND")
    net.set_defaults(net_parser=net)  # `run` prints its help when no SUBCOMMAND is given

    gen = command(nsub, "generate", help=GEN_HELP, description=GEN_DESCRIPTION, epilog=GEN_EPILOG)
    gen.add_argument("--seed", type=int, required=True, help="course seed, 0..2^31-1")
    gen.add_argument("--out", required=True, help="output folder (created)")
    gen.add_argument("--min-length-m", type=float, default=400.0, help="default: 400 (>= 400)")
    gen.add_argument("--max-length-m", type=float, default=1200.0, help="default: 1200 (<= 1200)")
    gen.add_argument(
        "--min-radius-m", type=float, default=15.0, help="tightest lane-centre arc (>= 15)"
    )
    gen.add_argument(
        "--features", default=None, help="comma list of: straight,arc,hairpin,chicane,sbend,"
        "polyline (default: all)",
    )  # fmt: skip
    gen.add_argument("--boxes", type=int, default=2, help="boxes per race in scenario.toml (0-4)")
    gen.set_defaults(func=generate_command)

    osm = command(nsub, "import-osm", help=OSM_HELP, description=OSM_DESCRIPTION, epilog=OSM_EPILOG)
    osm.add_argument("osm_file", help="OSM XML file (.osm)")
    osm.add_argument("--out", required=True, help="output folder (created)")
    osm.add_argument("--route", default=None, help="comma list of edge ids (default: longest)")
    osm.add_argument("--boxes", type=int, default=2, help="boxes per race in scenario.toml (0-4)")
    osm.set_defaults(func=import_osm_command)

    zoo = command(nsub, "zoo", help=ZOO_HELP, description=ZOO_DESCRIPTION, epilog=ZOO_EPILOG)
    zoo.add_argument("set", choices=("train", "validation", "test"), help="which set")
    zoo.add_argument("--build", action="store_true", help="build the courses (cached)")
    zoo.add_argument("--limit", type=int, default=None, help="only the first N courses")
    zoo.set_defaults(func=zoo_command)
    return net


def run(args: argparse.Namespace) -> int:
    """`coopdrive net` without a subcommand: its help, exit 2 (a subcommand sets its own)."""
    args.net_parser.print_help()
    return 2


def _boxes(n: int) -> int:
    if not 0 <= n <= 4:
        raise ConfigError(CLI, "--boxes", f"must be 0..4, got {n}")
    return n


def _params(args: argparse.Namespace):
    from sumo_net.generator import FEATURES, GeneratorParams

    feats = tuple(f.strip() for f in args.features.split(",")) if args.features else FEATURES
    try:
        return GeneratorParams(
            min_length_m=args.min_length_m,
            max_length_m=args.max_length_m,
            min_radius_m=args.min_radius_m,
            features=feats,
        )
    except ValueError as err:
        field, _, msg = str(err).partition(": ")
        flag = {"length": "--min-length-m/--max-length-m", "radius": "--min-radius-m"}
        raise ConfigError(CLI, flag.get(field, f"--{field.replace('_', '-')}"), msg) from None


def generate_command(args: argparse.Namespace) -> int:
    """Check the options, build the course, write its scenario, print what it is."""
    from sumo_net.course import generate_course
    from sumo_net.scenario_text import scenario_text

    if not 0 <= args.seed < 2**31:
        raise ConfigError(CLI, "--seed", f"must be in 0..2^31-1, got {args.seed}")
    params, boxes = _params(args), _boxes(args.boxes)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(CLI, "--out", f"{out} is a file")
    t0 = time.perf_counter()
    print(f"drawing course seed {args.seed} and building it with netconvert ...", file=sys.stderr)
    try:
        built = generate_course(args.seed, params, out)
    except ValueError as err:
        raise ConfigError(CLI, "--seed", str(err)) from None
    text = scenario_text(
        f"course_{args.seed}",
        built.net_file.name,
        built.route,
        description=f"generated course seed {args.seed}: {built.length_m:.0f} m, "
        f"{', '.join(sorted(set(built.features) - {'closure'}))}",
        boxes=boxes,
    )
    (out / "scenario.toml").write_text(text, encoding="utf-8")
    print(
        f"wrote {built.net_file} and {out / 'scenario.toml'}: {built.length_m:.1f} m loop, "
        f"{len(built.route)} edges, tightest lane radius {built.min_lane_radius_m:.1f} m, "
        f"{built.junction_kinks} angular junctions ({time.perf_counter() - t0:.1f} s)"
    )
    return 0


def import_osm_command(args: argparse.Namespace) -> int:
    """Import the OSM file, pick the route, write the scenario, print the route."""
    from sumo_net.osm import import_osm
    from sumo_net.scenario_text import scenario_text

    boxes = _boxes(args.boxes)
    src, out = Path(args.osm_file), Path(args.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(CLI, "--out", f"{out} is a file")
    route = [e.strip() for e in args.route.split(",") if e.strip()] if args.route else None
    made = not out.exists()
    print(f"importing {src} with netconvert ...", file=sys.stderr)
    try:
        imp = import_osm(src, out, route)
    except NetworkError:
        if made and out.is_dir() and not any(out.iterdir()):
            out.rmdir()
        raise
    name = "".join(c if c.isalnum() else "_" for c in src.stem.lower())[:40] or "osm"
    text = scenario_text(
        f"osm_{name}",
        imp.net_file.name,
        imp.route,
        description=f"OSM import of {src.name}: {imp.length_m:.0f} m two-lane route",
        boxes=boxes if imp.length_m >= 150.0 else 0,
    )
    (out / "scenario.toml").write_text(text, encoding="utf-8")
    print(
        f"wrote {imp.net_file} and {out / 'scenario.toml'}: route of {len(imp.route)} edges, "
        f"{imp.length_m:.1f} m"
    )
    return 0


def zoo_command(args: argparse.Namespace) -> int:
    """One line per zoo course: seed, and with --build its length and tightest radius."""
    from sumo_net.zoo import build_zoo_course, zoo_entries

    entries = zoo_entries(args.set)
    if args.limit is not None:
        if args.limit < 1:
            raise ConfigError(CLI, "--limit", f"must be >= 1, got {args.limit}")
        entries = entries[: args.limit]
    t0 = time.perf_counter()
    for i, entry in enumerate(entries):
        if not args.build:
            print(f"{args.set} seed {entry.seed}")
            continue
        b = build_zoo_course(entry)
        print(
            f"[{i + 1}/{len(entries)}] {args.set} seed {b.seed}: {b.length_m:7.1f} m, "
            f"tightest lane radius {b.min_lane_radius_m:5.1f} m, {b.junction_kinks} angular "
            f"junctions, {b.net_file}",
            flush=True,
        )
    if args.build:
        print(f"{len(entries)} courses in {time.perf_counter() - t0:.1f} s")
    return 0
