"""``w2m serve``: the read-only web viewer of the plan database (Starlette app, JSON API, static page).

:mod:`.app` builds the application over a repository, :mod:`.api` answers the JSON endpoints,
:mod:`.documents` and :mod:`.diff` turn the repository's records into the JSON they send; the page
itself (``static/``: HTML, JavaScript and CSS written by hand) draws the plans as SVG.
"""

from __future__ import annotations

from flows.viewer.app import create_app

__all__ = ["create_app"]
