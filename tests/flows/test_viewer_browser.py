"""``w2m serve`` in a real browser: the demo's database, a second plan version, headless Chromium.

The browser is the system's Chromium (Debian's ``chromium``; ``deploy/dev-browser.sh`` installs it and
prints its path, which ``make test`` passes as ``W2M_TEST_BROWSER``), driven by Playwright's Python
package; nothing is downloaded at test time. Without a browser or Playwright the tests are skipped,
unless ``W2M_REQUIRE_BROWSER=1`` (CI), which turns the skip into a failure. A screenshot of the room
view is kept in ``$W2M_TEST_ARTIFACTS`` (default: ``test-artifacts/`` under the repository root).
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import quote

import numpy as np
import pytest
from typer.testing import CliRunner

from flows.cli import app
from storage.repository import Repository
from storage.settings import StorageSettings, get_settings
from w2m_core.recordings import read_walk_csv, write_walk_csv
from w2m_core.types import Walk

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
ROOM = "room-01-complex"  # georeferenced; it gets a second version
LOCAL_ROOM = "room-02-real"  # the demo's last room has no georeference
CHROMIUM_ARGS = ["--no-sandbox", "--headless=new", "--disable-gpu", "--disable-dev-shm-usage"]
ENABLE = (
    "browser tests are off: install Debian's chromium (bash deploy/dev-browser.sh prints its path; "
    "pass it as W2M_TEST_BROWSER) and the playwright Python package (pip install playwright)"
)


def _skip(why: str) -> None:
    if os.environ.get("W2M_REQUIRE_BROWSER") == "1":
        pytest.fail(f"{why} (W2M_REQUIRE_BROWSER=1 forbids skipping)")
    pytest.skip(why)


def find_browser() -> str | None:
    """``W2M_TEST_BROWSER``, else a Chromium on PATH."""
    named = os.environ.get("W2M_TEST_BROWSER")
    if named:
        return named if Path(named).is_file() else None
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if found := shutil.which(name):
            return found
    return None


def artifacts_dir() -> Path:
    out = Path(os.environ.get("W2M_TEST_ARTIFACTS") or ROOT / "test-artifacts")
    out.mkdir(parents=True, exist_ok=True)
    return out


@pytest.fixture(scope="session")  # session: found (or skipped) before the Prefect server starts
def browser_path() -> str:
    path = find_browser()
    if path is None:
        _skip(ENABLE + f" (no browser found; W2M_TEST_BROWSER={os.environ.get('W2M_TEST_BROWSER')!r})")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        _skip(ENABLE + " (the playwright package is not installed)")
    assert path is not None
    return path


@pytest.fixture(scope="module")
def data_dir(browser_path: str, prefect_api: None, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The demo's database (three rooms), then a second version of ROOM from one more walk.

    Made only once a browser is found (``browser_path`` first), on the session's Prefect server.
    """
    out = tmp_path_factory.mktemp("viewer") / "demo"
    data = out / "data"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("W2M_DATA_DIR", str(data))
        for var in ("W2M_DATABASE_URL", "W2M_BLOB_ROOT", "W2M_DASK_ADDRESS", "W2M_INBOX"):
            mp.delenv(var, raising=False)
        get_settings.cache_clear()
        r = CliRunner().invoke(app, ["demo", "--rooms", "3", "--out", str(out)])
        assert r.exit_code == 0, r.output
        room_dir = out / "inbox" / ROOM
        walk = read_walk_csv(room_dir / "1-trajectory.csv")
        write_walk_csv(Walk(walk.t_s, walk.xy_m + np.array([0.15, -0.1])), room_dir / "5-walked-again.csv")
        r = CliRunner().invoke(app, ["nightly", str(out / "inbox")])
        assert r.exit_code == 0, r.output
    get_settings.cache_clear()
    return data


@pytest.fixture(scope="module")
def repo(data_dir: Path) -> Iterator[Repository]:
    settings = StorageSettings(database_url=f"sqlite:///{data_dir / 'walk2map.db'}", data_dir=data_dir)
    with Repository.open(settings, upgrade_empty=False) as r:
        yield r


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@pytest.fixture(scope="module")
def base_url(data_dir: Path) -> Iterator[str]:
    """``w2m serve`` on a free loopback port, as a subprocess."""
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("W2M_")}
    env["W2M_DATA_DIR"] = str(data_dir)
    w2m = Path(sys.executable).with_name("w2m")
    cmd = [str(w2m)] if w2m.exists() else [sys.executable, "-m", "flows.cli"]
    proc = subprocess.Popen(
        [*cmd, "serve", "--port", str(port)], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT
    )
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(300):
            if proc.poll() is not None:
                out = proc.stdout.read().decode() if proc.stdout else ""
                pytest.fail(f"w2m serve exited with {proc.returncode}: {out}")
            try:
                with urllib.request.urlopen(f"{url}/api/config", timeout=1) as r:
                    if r.status == 200:
                        break
            except OSError:
                time.sleep(0.1)
        else:
            pytest.fail(f"w2m serve did not answer on {url} within a minute")
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="module")
def page(browser_path: str, base_url: str) -> Iterator[Any]:
    """A Chromium page on the viewer; fails the test on a script error or a request elsewhere."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=browser_path, args=CHROMIUM_ARGS)
        pg = browser.new_page(viewport={"width": 1440, "height": 1500})
        problems: list[str] = []
        pg.on("pageerror", lambda e: problems.append(f"script error: {e}"))
        pg.on(
            "console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None
        )
        pg.on("request", lambda r: None if r.url.startswith((base_url, "data:")) else problems.append(r.url))
        pg.problems = problems
        yield pg
        browser.close()


def _open(page: Any, base_url: str, fragment: str, selector: str) -> None:
    """Load the page afresh at ``#fragment`` and wait until its route has been drawn."""
    page.goto("about:blank")
    page.goto(f"{base_url}/#{fragment}")
    # selectors and expect() only: the page's Content-Security-Policy forbids evaluating strings
    page.wait_for_selector(f"body[data-ready={json.dumps('#' + fragment)}]", timeout=20_000)
    page.wait_for_selector(selector, timeout=20_000)


def _room(key: str) -> str:
    return "/room/" + quote(key, safe="")


def check_a_room_shows_its_plan_counts_layers_and_walks(page: Any, base_url: str, repo: Repository) -> None:
    t0 = time.monotonic()
    stored = repo.current_plan(ROOM)
    assert stored is not None and stored.version == 2
    n_doors, n_furniture = len(stored.plan.doors), len(stored.plan.furniture.geoms)
    _open(page, base_url, _room(ROOM), "#plan-svg [data-kind=door]")
    assert page.get_attribute("#count-doors", "data-count") == str(n_doors)
    assert page.get_attribute("#count-furniture", "data-count") == str(n_furniture)
    assert page.inner_text("#room-title") == ROOM
    assert page.locator("#plan-svg [data-kind=door]").count() == n_doors
    assert page.locator("#plan-svg [data-kind=furniture]").count() == n_furniture
    assert page.locator("#plan-svg [data-kind=footprint]").count() == 1
    assert (
        page.locator("#plan-svg .north-arrow").count() == 1
        and page.locator("#plan-svg .scale-bar").count() == 1
    )
    assert page.locator("#door-table tbody tr").count() == n_doors

    # the walks: every walk of the version listed, the fused ones drawn in the room
    n_walks = len(stored.walk_ids)
    assert page.locator("#walk-table tbody tr").count() == n_walks
    n_fused = repo.fused_walk_counts([stored.summary.plan_id])[stored.summary.plan_id]
    assert page.locator("#plan-svg [data-kind=walk][data-fused=true]").count() == n_fused

    # the confidence layers colour doors and furniture and label them; the legend shows the ramp
    assert page.is_hidden("#confidence-legend") and page.locator(".door-confidence-label").count() == 0
    plain = page.get_attribute("#plan-svg [data-kind=door]", "stroke")
    page.check("#layer-door-confidence")
    assert page.locator(".door-confidence-label").count() == n_doors and page.is_visible("#confidence-legend")
    assert page.get_attribute("#plan-svg [data-kind=door]", "stroke") != plain
    page.check("#layer-furniture-confidence")
    assert page.locator(".furniture-confidence-label").count() == n_furniture
    page.uncheck("#layer-interior")
    assert page.locator("#plan-svg [data-kind=footprint]").count() == 0
    page.check("#layer-interior")
    path = artifacts_dir() / "viewer-room.png"
    page.screenshot(path=str(path))
    assert path.stat().st_size > 10_000
    page.uncheck("#layer-door-confidence")
    page.uncheck("#layer-furniture-confidence")
    assert page.problems == []
    print(f"room view checked in {time.monotonic() - t0:.1f} s; screenshot {path}")


def check_two_versions_are_compared(page: Any, base_url: str, repo: Repository) -> None:
    _open(page, base_url, _room(ROOM), "#history-table tbody tr")
    history = repo.plan_history(ROOM)
    assert page.locator("#history-table tbody tr").count() == len(history) == 2
    page.check("#history-table input[name=diff-a][value='1']")
    page.check("#history-table input[name=diff-b][value='2']")
    page.click("#compare-button")
    page.wait_for_selector("#diff-table tbody tr[data-metric=n_doors]")
    a, b = repo.plan_version(ROOM, 1), repo.plan_version(ROOM, 2)
    expect_doors = len(b.plan.doors) - len(a.plan.doors)
    assert float(page.get_attribute("tr[data-metric=n_doors]", "data-change") or "nan") == expect_doors
    walks = float(page.get_attribute("tr[data-metric=n_walks]", "data-change") or "nan")
    assert walks == b.summary.n_walks - a.summary.n_walks == 1
    area = float(page.get_attribute("tr[data-metric=area_m2]", "data-change") or "nan")
    assert area == pytest.approx(b.summary.area_m2 - a.summary.area_m2, abs=1e-3)
    assert page.locator("#diff-svg .outline-a [data-kind=footprint]").count() == 1
    assert page.locator("#diff-svg .outline-b [data-kind=footprint]").count() == 1
    assert "IoU" in page.inner_text("#diff-footprint")

    page.select_option("#version-select", "1")  # an older version's plan
    page.wait_for_selector(f"#count-doors[data-count='{len(a.plan.doors)}']")
    assert page.locator("#plan-svg [data-kind=door]").count() == len(a.plan.doors)
    assert page.problems == []


def check_a_local_room_has_a_scale_but_no_north_and_its_unfused_walks_apart(
    page: Any, base_url: str, repo: Repository
) -> None:
    _open(page, base_url, _room(LOCAL_ROOM), "#plan-svg [data-kind=footprint]")
    assert (
        page.locator("#plan-svg .scale-bar").count() == 1
        and page.locator("#plan-svg .north-arrow").count() == 0
    )
    assert "local" in page.inner_text("#room-frame")
    stored = repo.current_plan(LOCAL_ROOM)
    assert stored is not None
    reg = stored.plan.registration
    n_left_out = 0 if reg is None else len(reg.walks_not_fused)
    assert page.locator("#walks-apart-list .thumb-card").count() == n_left_out
    assert page.locator("#walk-table tr.walk-not-fused").count() == n_left_out
    assert page.locator("#plan-svg [data-kind=walk]").count() == len(stored.walk_ids) - n_left_out
    assert page.problems == []


def check_the_building_draws_its_georeferenced_rooms_and_search_filters(
    page: Any, base_url: str, repo: Repository
) -> None:
    from playwright.sync_api import expect

    _open(page, base_url, "/", "#tree .room-link")
    assert page.locator("#tree .room-link").count() == len(repo.rooms()) == 3
    page.click("#tree .tree-building-name")
    page.wait_for_selector("#building-svg .building-room")
    geo = [r.room_key for r in repo.rooms() if r.is_georeferenced]
    drawn = page.locator("#building-svg .building-room")
    assert sorted(drawn.nth(k).get_attribute("data-room-key") for k in range(drawn.count())) == geo
    assert page.locator("#building-svg .north-arrow").count() == 1
    assert page.locator("#building-svg .scale-bar").count() == 1
    assert LOCAL_ROOM in page.inner_text("#building-local")
    page.fill("#search", "02-re")
    expect(page.locator("#tree .room-link")).to_have_count(1)
    assert page.inner_text("#tree .room-link") == LOCAL_ROOM
    page.fill("#search", "")
    expect(page.locator("#tree .room-link")).to_have_count(3)
    assert page.problems == []


def test_the_viewer_in_a_browser(page: Any, base_url: str, repo: Repository) -> None:
    """One test (one demo database, one server, one browser, even under xdist), four checks in turn."""
    for check in (
        check_a_room_shows_its_plan_counts_layers_and_walks,
        check_two_versions_are_compared,
        check_a_local_room_has_a_scale_but_no_north_and_its_unfused_walks_apart,
        check_the_building_draws_its_georeferenced_rooms_and_search_filters,
    ):
        check(page, base_url, repo)
