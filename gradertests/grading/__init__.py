"""The grading engine: `make grade`, its sandbox, feedback and report."""
