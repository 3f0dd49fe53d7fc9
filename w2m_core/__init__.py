"""walk2map: floor plans from indoor walks (the pure science; no database, no Prefect)."""
