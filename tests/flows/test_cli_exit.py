"""How the ``w2m`` console script ends: planning commands skip the interpreter's teardown, with the same results."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from flows.cli import FAST_EXIT_COMMANDS, exit_status, main
from tests.common import rectangle_loop
from w2m_core.recordings import write_walk_csv

W2M = [sys.executable, "-c", "import sys; from flows.cli import main; sys.exit(main())"]
"""The console script as ``pyproject.toml`` declares it (``flows.cli:main``)."""


@pytest.fixture
def env(tmp_path: Path) -> dict[str, str]:
    e = {k: v for k, v in os.environ.items() if not k.startswith("W2M_")}
    e["W2M_DATA_DIR"] = str(tmp_path / "w2m-data")
    return e


def _w2m(args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*W2M, *args], capture_output=True, text=True, env=env, timeout=300)


def test_the_console_script_is_main() -> None:
    text = (Path(__file__).resolve().parents[2] / "pyproject.toml").read_text()
    assert 'w2m = "flows.cli:main"' in text


def test_planning_a_room_writes_the_plan_and_reports_it_through_a_pipe(
    tmp_path: Path, env: dict[str, str]
) -> None:
    walk, out = tmp_path / "walk.csv", tmp_path / "plan.geojson"
    write_walk_csv(rectangle_loop(4.0, 3.0), walk)
    res = _w2m(["plan", str(walk), "--out", str(out)], env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith(f"{out}: footprint ") and "w2m-cascade-" in res.stdout  # flushed
    plan = json.loads(out.read_text())
    assert plan["type"] == "FeatureCollection" and plan["features"]


def test_bad_input_still_exits_2_with_its_error(tmp_path: Path, env: dict[str, str]) -> None:
    res = _w2m(["plan", str(tmp_path / "missing.csv"), "--out", str(tmp_path / "p.geojson")], env)
    assert res.returncode == 2
    assert "w2m: error:" in res.stderr and "missing.csv" in res.stderr
    assert not (tmp_path / "p.geojson").exists()


def test_a_usage_error_still_exits_2(env: dict[str, str]) -> None:
    res = _w2m(["plan", "--no-such-option"], env)
    assert res.returncode == 2 and "No such option" in res.stderr


def test_plan_many_of_only_bad_rooms_exits_2(tmp_path: Path, env: dict[str, str]) -> None:
    rooms = tmp_path / "rooms"
    (rooms / "empty-room").mkdir(parents=True)
    res = _w2m(["plan-many", str(rooms), "--out", str(tmp_path / "out")], env)
    assert res.returncode == 2 and "skipped room empty-room" in res.stderr
    assert json.loads((tmp_path / "out" / "failed.json").read_text()).keys() == {"empty-room"}


ATEXIT_PROBE = [
    sys.executable,
    "-c",
    "import atexit, sys; atexit.register(print, 'teardown ran', file=sys.stderr)\n"
    "from flows.cli import main; sys.exit(main())",
]
"""The console script with an exit handler of its own: it runs only when the interpreter tears down."""


def test_a_planning_command_skips_the_teardown_and_other_commands_do_not(
    tmp_path: Path, env: dict[str, str]
) -> None:
    assert {"plan", "plan-many"} == FAST_EXIT_COMMANDS
    walk = tmp_path / "walk.csv"
    write_walk_csv(rectangle_loop(4.0, 3.0), walk)
    fast = subprocess.run(
        [*ATEXIT_PROBE, "plan", str(walk), "--out", str(tmp_path / "p.geojson")],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert fast.returncode == 0 and "teardown ran" not in fast.stderr
    for args in (["--help"], ["plans", "list"]):
        slow = subprocess.run([*ATEXIT_PROBE, *args], capture_output=True, text=True, env=env, timeout=300)
        assert slow.returncode == 0 and "teardown ran" in slow.stderr, args


def test_in_process_main_raises_as_typer_does() -> None:
    """Called with arguments, even a planning command returns to the caller (no process exit)."""
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--help"])
    assert exc.value.code == 0


@pytest.mark.parametrize(("code", "status"), [(None, 0), (0, 0), (2, 2), (3, 3)])
def test_exit_status_of_a_number(code: int | None, status: int) -> None:
    assert exit_status(SystemExit(code)) == status


def test_exit_status_of_a_message_prints_it_and_is_1(capsys: pytest.CaptureFixture[str]) -> None:
    assert exit_status(SystemExit("gone wrong")) == 1
    assert capsys.readouterr().err == "gone wrong\n"
