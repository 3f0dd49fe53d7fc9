"""Thin orchestration: the command line, the demo, and (later) Prefect flows."""
