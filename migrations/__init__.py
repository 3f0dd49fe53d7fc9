"""The Alembic migrations of walk2map, installed as ``storage.migrations`` (see setup.py)."""
