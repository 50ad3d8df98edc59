"""What is done with races: running them, their result and replay files, the run folder,
metrics and statistics."""
