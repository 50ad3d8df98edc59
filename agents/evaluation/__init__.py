"""Batch evaluation: a matrix of scenarios x models x populations x V2V settings x seeds,
raced in parallel worker processes (or on Ray), resumable after a kill.

`engine.evaluate` runs a matrix (`coopdrive evaluate` and `coopdrive reproduce` both call
it); `cell.Cell` is the results contract (DIR/matrix.json); the matrix format, results
files and resume rules are in docs/evaluation.md. Nothing is imported here, so that the
report can read `cell` without the matrix machinery.
"""
