"""Batch evaluation: a matrix of scenarios x models x populations x V2V settings x seeds,
raced in parallel worker processes (or on Ray), resumable after a kill.

`engine.evaluate` runs a matrix (`coopdrive evaluate` and `coopdrive reproduce` both call
it); the results contract it writes (DIR/matrix.json) is `agents.runs.cell.Cell`, which
the report reads without this package; the matrix format, results files and resume rules
are in docs/evaluation.md. Nothing is imported here.
"""
