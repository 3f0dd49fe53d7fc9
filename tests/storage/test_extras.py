"""A missing optional extra is a typed error that names the extra to install."""

from __future__ import annotations

import sys

import pytest

from storage.engine import make_engine
from storage.extras import MissingExtraError, import_extra
from w2m_core.errors import W2MError


def test_import_extra_returns_the_module() -> None:
    assert import_extra("json", "postgres") is sys.modules["json"]


def test_missing_module_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "prefect_dask", None)  # as if not installed
    with pytest.raises(MissingExtraError, match=r"pip install 'walk2map\[dask\]'") as info:
        import_extra("prefect_dask", "dask")
    assert isinstance(info.value, W2MError) and isinstance(info.value, ModuleNotFoundError)
    assert info.value.name == "prefect_dask"


def test_postgres_url_without_psycopg(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "psycopg", None)
    with pytest.raises(MissingExtraError, match=r"PostgreSQL.*pip install 'walk2map\[postgres\]'"):
        make_engine("postgresql://w2m@127.0.0.1:1/w2m")
    make_engine("sqlite://").dispose()  # SQLite needs no extra
