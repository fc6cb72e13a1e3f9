"""The wing's schedule, minimum-load and refined certification, and checks."""
