"""Synthetic rooms, walks and data-set samples."""
