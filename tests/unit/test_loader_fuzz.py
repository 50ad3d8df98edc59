"""A fuzzed scenario loader: random TOML trees (the schema's keys with random values,
random keys, random nesting) and random `extends` chains, through `coopdrive check`.

Every example must be accepted (exit 0) or refused with exit 2 and one line
``coopdrive: error: ...`` - never a traceback, never more than a few seconds. The default
run is short; ``-m slow`` runs many more examples.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import math
import tempfile
import time
import types
import typing
from pathlib import Path
from typing import Any, Literal, Union

import pytest
from conftest import SCRIPTED, STAGE1

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from agents.cli import main  # noqa: E402
from cosim.scenario.files import toml_value  # noqa: E402
from cosim.scenario.schema import ScenarioConfig  # noqa: E402

EXAMPLE_LIMIT_S = 5.0  # what one example may take, at most (on a loaded 2-core machine)

# -- values ----------------------------------------------------------------------------
EXTREME_FLOATS = [0.0, -0.0, 1e-300, 1e308, -1e308, math.inf, -math.inf, math.nan, 1e6, -1e6]
EXTREME_INTS = [0, -1, 1, 2**31, -(2**31), 2**63 - 1, -(2**63), 10**9, 10**18]
ODD_STRINGS = ["", " ", "x" * 5000, "a\nb", "\x00", "../../etc/passwd", "/dev/zero", "/", ".",
               "é€😀", "${HOME}", "nan", "inf", "true"]  # fmt: skip

junk = st.recursive(
    st.one_of(
        st.booleans(),
        st.integers(-(2**64), 2**64),
        st.floats(allow_nan=True, allow_infinity=True),
        st.text(max_size=40),
        st.sampled_from(ODD_STRINGS),
    ),
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=12), inner, max_size=4)
    ),
    max_leaves=8,
)


def _number(meta: dict, integer: bool) -> st.SearchStrategy:
    lo = next((meta[k] for k in ("ge", "gt") if meta.get(k) is not None), -1e3)
    hi = next((meta[k] for k in ("le", "lt") if meta.get(k) is not None), lo + 1e3)
    if integer:
        near = st.integers(int(max(lo, -1e6)) - 2, int(min(hi, 1e6)) + 2)
        return st.one_of(near, st.sampled_from(EXTREME_INTS))
    near = st.floats(float(lo) - 1.0, float(hi) + 1.0, allow_nan=False)
    return st.one_of(near, st.sampled_from(EXTREME_FLOATS), st.integers(-10, 10))


def value_for(tp: Any, meta: dict, depth: int = 0) -> st.SearchStrategy:
    """Mostly well-typed values for annotation `tp` (often out of range), sometimes junk."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (Union, types.UnionType):
        return st.one_of([value_for(a, meta, depth) for a in args if a is not type(None)])
    if origin is Literal:
        return st.one_of(st.sampled_from(args), st.text(max_size=10))
    if dataclasses.is_dataclass(tp):
        return table_for(tp, depth + 1) if depth < 3 else junk
    if origin is tuple:
        item = args[0] if len(args) == 2 and args[1] is Ellipsis else (args[0] if args else Any)
        return st.lists(value_for(item, meta, depth + 1), max_size=4)
    if tp is bool:
        return st.booleans()
    if tp is int:
        return _number(meta, integer=True)
    if tp is float:
        return _number(meta, integer=False)
    if tp is str:
        return st.one_of(st.from_regex(r"[a-z][a-z0-9_]{0,8}", fullmatch=True),
                         st.sampled_from(ODD_STRINGS))  # fmt: skip
    if tp is Path:
        return st.sampled_from(["../../../sumo_net/urban_track.net.xml", "missing.net.xml",
                                "/dev/zero", ".", "/", ""])  # fmt: skip
    return junk


def table_for(cls: type, depth: int = 0) -> st.SearchStrategy:
    """A table of `cls`: a random subset of its keys, sometimes an unknown key too."""
    hints = typing.get_type_hints(cls)
    fields = [f for f in dataclasses.fields(cls) if f.init and not f.metadata.get("internal")]
    pairs = {f.name: value_for(hints[f.name], dict(f.metadata), depth) for f in fields}

    @st.composite
    def table(draw) -> dict[str, Any]:
        keys = draw(st.lists(st.sampled_from(sorted(pairs)), max_size=5, unique=True))
        out = {k: draw(pairs[k]) for k in keys}
        if draw(st.integers(0, 4)) == 0:  # now and then a key the schema does not know
            out[draw(st.text(min_size=1, max_size=12))] = draw(junk)
        return out

    return table()


# -- TOML out --------------------------------------------------------------------------
def toml_doc(tree: dict[str, Any]) -> str:
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in tree.items())


SCENARIO_TREES = table_for(ScenarioConfig)  # built once: strategies are costly to build

# -- chains ------------------------------------------------------------------------------
PARENTS = st.sampled_from(["base", "base", "base", "missing", "dev_zero", "folder", "self",
                           "cycle", "none"])  # fmt: skip


@st.composite
def chains(draw) -> list[tuple[dict[str, Any], str]]:
    """1-3 files, each (tree, what it extends): the next file, or at the end one of PARENTS."""
    n = draw(st.integers(1, 3))
    return [(draw(SCENARIO_TREES), draw(PARENTS)) for _ in range(n)]


def write_chain(folder: Path, chain: list[tuple[dict[str, Any], str]]) -> Path:
    targets = {"base": str(STAGE1), "missing": "nowhere.toml", "dev_zero": "/dev/zero",
               "folder": str(SCRIPTED), "self": "f0.toml", "cycle": "f0.toml"}  # fmt: skip
    for i, (tree, parent) in enumerate(chain):
        body = dict(tree)
        if i + 1 < len(chain):
            body["extends"] = f"f{i + 1}.toml"
        elif parent != "none":
            body["extends"] = targets[parent] if parent != "self" else f"f{i}.toml"
        (folder / f"f{i}.toml").write_text(toml_doc(body), encoding="utf-8")
    return folder / "f0.toml"


def check_one(path: Path) -> tuple[int, str, float]:
    err, out = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        rc = main(["check", str(path)])
    return rc, err.getvalue(), time.perf_counter() - t0


def assert_accepted_or_one_line(rc: int, err: str, took_s: float) -> None:
    assert took_s < EXAMPLE_LIMIT_S, f"took {took_s:.1f} s"
    assert "Traceback" not in err
    if rc == 0:
        return
    lines = err.strip().splitlines()
    assert rc == 2, (rc, err)
    assert len(lines) == 1 and lines[0].startswith("coopdrive: error: "), lines
    assert len(lines[0]) <= 700, len(lines[0])


QUIET = [HealthCheck.too_slow, HealthCheck.data_too_large]
FAST = settings(max_examples=200, deadline=None, derandomize=True, suppress_health_check=QUIET)
LONG = settings(max_examples=3000, deadline=None, suppress_health_check=QUIET)


TOKENS = ["[[vehicles]]", "[physics]", "[obstacles]", "name", "substeps", "inf", "nan", "1e999",
          "true", "'''", '"""', "extends", "/dev/zero", "\\u0000"]  # fmt: skip


def _chain_case(chain: list[tuple[dict[str, Any], str]]) -> None:
    with tempfile.TemporaryDirectory() as d:
        assert_accepted_or_one_line(*check_one(write_chain(Path(d), chain)))


def _text_case(text: str) -> None:
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "s.toml"
        path.write_text(f'extends = "{STAGE1}"\n{text}', encoding="utf-8", errors="replace")
        assert_accepted_or_one_line(*check_one(path))


@FAST
@given(chains())
def test_random_scenario_trees_and_extends_chains(chain) -> None:
    _chain_case(chain)


@FAST
@given(st.lists(st.sampled_from([*'[]{}="., \n#abc01-_+eE', *TOKENS]), max_size=60).map("".join))
def test_random_toml_text(text) -> None:
    _text_case(text)


@pytest.mark.slow
@LONG
@given(chains())
def test_random_scenario_trees_long(chain) -> None:
    _chain_case(chain)
