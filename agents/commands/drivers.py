"""`coopdrive drivers`: the registered drivers by name."""

from __future__ import annotations

import argparse


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register `drivers`."""
    return sub.add_parser("drivers", help="list the registered drivers")


def run(args: argparse.Namespace) -> int:
    """Print each registered driver and its one-line description."""
    from cosim.drivers import available_drivers

    for name, desc in available_drivers().items():
        print(f"{name:16s} {desc}")
    print(f"{'agent':16s} the learning agent (actions from the trainer or the caller)")
    return 0
