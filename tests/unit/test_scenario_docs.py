"""docs/scenario_format.md is generated from the schema and must be up to date (CI runs
``python -m cosim.scenario.docs --check`` too)."""

from __future__ import annotations

from cosim.scenario import docs


def test_generated_scenario_format_is_up_to_date() -> None:
    assert docs.main(["--check"]) == 0, "run: python -m cosim.scenario.docs"


def test_every_table_is_documented() -> None:
    text = docs.render()
    for table in ("[population]", "[traffic]", "[[traffic.flows]]", "[sumo]", "[v2v]"):
        assert f"## {table}" in text
    assert "mappingproxy" not in text and "`outputs`" in text
