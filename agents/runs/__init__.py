"""What is done with races: running them, their result and replay files, the run folder,
metrics and statistics, and the evaluation's results contract (`cell.Cell`, matrix.json)
that `agents.evaluation` writes and `agents.report` reads."""
