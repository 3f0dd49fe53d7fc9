"""Thin Prefect flows and the ``w2m`` command line: load, call the core, save."""

import os

# This machine (and most production sites) cannot reach Prefect's telemetry endpoint; do not try.
os.environ.setdefault("PREFECT_SERVER_ANALYTICS_ENABLED", "false")
