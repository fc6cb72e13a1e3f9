"""The ``[[surface]]`` section's schedule, baselines, robust margin and checks."""
