"""``faceinspect sweep``: grid expansion, the tables, resuming after Ctrl+C, a real Dask cluster
(``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1), the ``--scheduler`` option's
checks, and the estimate from the first cell that a long sweep needs ``--yes`` for."""

import itertools
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq
import pytest
from textual.coordinate import Coordinate

from faceinspect import paths
from faceinspect.cli.main import main
from faceinspect.engine.sweep import Cell, expand_grid, run_cells
from faceinspect.errors import InputError
from faceinspect.io.setup import read_setup
from faceinspect.io.sweep import SweepBlock, parse_sweep
from faceinspect.reports.sweep_store import SweepStore
from faceinspect.reports.sweep_tables import SWEEP_COLUMNS

REPO = Path(__file__).resolve().parent.parent
# 2 algorithms x 3 radii x 2 exponents: 12 distinct cells
GRID = ["--algorithms", "barycentrics2,surfaceoriented", "--weights", "distance", "--radii", "10,20,30",
        "--param", "local=1,2"]
NUMBERS = ("mean_roughness", "variance", "lve_mm2", "lve_mm", "mve_mm", "aperture_ratio", "control_residual",
           "frame_rank_lve")


def env() -> dict:
    out = dict(os.environ)
    out["PYTHONPATH"] = str(REPO) + os.pathsep + out.get("PYTHONPATH", "")
    return out


def block(**values) -> SweepBlock:
    return SweepBlock({k: v.split(",") for k, v in values.items()})


def by_cell(rows):
    return {r["cell"]: r for r in rows}


def assert_same_numbers(rows, reference):
    assert set(by_cell(rows)) == set(by_cell(reference))
    ref = by_cell(reference)
    for row in rows:
        for name in ("profile", "algorithm", "weights", "radius", "params", "discontinuity", *NUMBERS):
            expected = ref[row["cell"]][name]
            assert row[name] == (pytest.approx(expected, rel=1e-12, abs=1e-15) if isinstance(expected, float) else expected), name


# -- grid ----------------------------------------------------------------------------------------
def test_identical_cells_share_a_run_and_an_algorithm_without_weights_runs_once():
    setup = read_setup(paths.DEFAULT_SETUP)
    grid = expand_grid([block(algorithms="barycentrics2,barycentrics1", weights="none,distance", radii="10,30")], setup)
    # barycentrics2: none (the radii collapse) + distance x 2 radii; barycentrics1: once, without weights
    assert grid.points == 8 and len(grid.cells) == 4 and grid.shared == 4
    assert grid.left_out == {"a radius applies only with weights": 2, "barycentrics1 takes no weights or radius": 4}
    assert [(c.variant.algorithm, c.variant.weights, str(c.variant.radius)) for c in grid.cells] == [
        ("barycentrics2", "none", "None"), ("barycentrics2", "distance", "10"), ("barycentrics2", "distance", "30"),
        ("barycentrics1", "none", "None")]
    assert all(isinstance(c, Cell) and c.profile == "default" for c in grid.cells)
    defaults = expand_grid([block(algorithms="barycentrics2", weights="distance", radii="10", local="2,1"),
                            block(algorithms="barycentrics2", weights="distance", radii="10")], setup)
    assert defaults.points == 3 and len(defaults.cells) == 2  # local=2 is the default: one run


def test_sweeps_run_what_was_asked_and_leave_out_what_does_not_apply():
    setup = read_setup(paths.DEFAULT_SETUP)
    # the grid: harmonic takes no weights, and used to be skipped at every one of its points
    grid = expand_grid([block(algorithms="barycentrics2,geometric,renato3,harmonic", weights="distance,planarbones",
                              radii="10,30,60%")], setup)
    assert grid.points == 24 and len(grid.cells) == 3 * 6 + 1
    assert [c.variant.label for c in grid.cells][-1] == "harmonic"
    assert grid.left_out == {"harmonic takes no weights or radius": 6}
    assert grid.notes() == ["24 grid points, 19 distinct cells (5 grid points share a run with an identical cell)",
                            "harmonic takes no weights or radius: left out of 6 grid points"]
    # a weight system's exponents only with their weights; an algorithm's parameter only for it
    grid = expand_grid([block(algorithms="barycentrics2,harmonic", weights="none,distance,planarbones", radii="10,30",
                              local="1,3", n="1,2")], setup)
    # barycentrics2: none once, distance 2 radii x 2 local, planarbones 2 radii x 2 n; harmonic once
    assert grid.points == 2 * 3 * 2 * 2 * 2 and len(grid.cells) == 1 + 4 + 4 + 1
    assert grid.left_out == {"a radius applies only with weights": 8, "local applies only with distance weights": 16,
                             "n applies only with planarbones weights": 16, "local is not a parameter of harmonic": 24,
                             "n is not a parameter of harmonic": 24, "harmonic takes no weights or radius": 24}
    labels = [c.variant.label for c in grid.cells]
    assert labels[0] == "barycentrics2" and "barycentrics2 + planarbones r=10 (n=2.0)" in labels
    assert not any("local" in label and "planarbones" in label for label in labels)
    # rbf: epsilon changes nothing for the thin-plate spline without smoothing; support only for Wendland C2
    grid = expand_grid([block(algorithms="rbf", kernel="thin_plate_spline,gaussian,wendland_c2", epsilon="0.05,0.1",
                              support="30,60")], setup)
    assert grid.points == 12 and len(grid.cells) == 1 + 2 + 2
    assert grid.left_out == {"epsilon applies only with a gaussian, (inverse) multiquadric or inverse quadratic kernel, "
                             "or thin_plate_spline with smoothing > 0": 8, "support applies only with kernel wendland_c2": 8}


def test_the_sweep_prints_its_grid_and_skipped_means_already_done(tmp_path, capsys):
    args = ["sweep", "--algorithms", "barycentrics2,harmonic", "--weights", "distance", "--radii", "10,30",
            "--out", str(tmp_path / "out"), "--workers", "1"]
    assert main(args) == 0
    printed = " ".join(capsys.readouterr().out.split())  # rich wraps lines at the terminal's width
    assert "sweep: 4 grid points, 3 distinct cells (1 grid point shares a run with an identical cell)" in printed
    assert "harmonic takes no weights or radius: left out of 2 grid points" in printed
    assert "running 3 cells" in printed and "skipping" not in printed
    rows = pq.read_table(tmp_path / "out" / "sweep.parquet").to_pylist()
    assert [r["algorithm"] for r in rows] == ["barycentrics2", "barycentrics2", "harmonic"]
    assert main(args) == 0
    printed = " ".join(capsys.readouterr().out.split())
    assert "skipping 3 cells finished earlier" in printed and "running 0 cells" in printed


def test_a_parameter_no_algorithm_of_the_block_declares_is_an_error_before_anything_runs(tmp_path):
    setup = read_setup(paths.DEFAULT_SETUP)
    with pytest.raises(InputError, match="barycentrics2 has no parameter 'alpha'"):
        expand_grid([block(algorithms="barycentrics2,geometric", alpha="1,2")], setup)
    grid = expand_grid([block(algorithms="renato2,barycentrics2", alpha="1,2")], setup)  # renato2's alpha
    assert len(grid.cells) == 3 and grid.left_out == {"alpha is not a parameter of barycentrics2": 2}
    sweep = tmp_path / "grid.txt"
    sweep.write_text("# a grid\nalgorithms=rbf\nradii=10\n\nalgorithm=barycentrics2\nkernel=gaussian\n")
    with pytest.raises(InputError) as info:
        expand_grid(parse_sweep(sweep.read_text(), sweep), setup)
    assert str(info.value).startswith(f"{sweep}:6: ") and "kernel" in str(info.value)
    assert main(["sweep", "--param", "nosuch=1", "--out", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out").exists()


def test_bad_values_and_names_are_one_line_errors(tmp_path, capsys):
    for args, expected in ((["--profiles", "nosuch"], "no profile named 'nosuch'"),
                           (["--radii", "ten", "--weights", "distance"], "radii: expected a non-negative number"),
                           (["--weights", "distance"], "needs a radius"),
                           (["--algorithms", "nosuch"], "unknown algorithm 'nosuch'"),
                           (["--param", "local"], "--param: expected NAME=V1,V2")):
        assert main(["sweep", *args, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert expected in err and len(err.strip().splitlines()) == 1
    bad = tmp_path / "bad.txt"
    bad.write_text("algorithms=barycentrics2\nradii 10\n")
    assert main(["sweep", "--file", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert f"{bad}:2: expected 'key=value'" in capsys.readouterr().err


def test_options_fill_what_the_blocks_of_a_sweep_file_leave_out(tmp_path):
    from faceinspect.cli.main import build_parser
    from faceinspect.cli.sweep import sweep_blocks

    sweep = tmp_path / "two.txt"
    sweep.write_text("algorithms=renato2,renato3\nalpha=1, 4\n\n# Distance weights: the radii come from --radii\n"
                     "interpolation=barycentrics2\nweights=distance\n")
    args = build_parser().parse_args(["sweep", "--file", str(sweep), "--radii", "10,30,50%", "--out", str(tmp_path / "o")])
    grid = expand_grid(sweep_blocks(args), read_setup(paths.DEFAULT_SETUP))
    # block 1: 2 algorithms x 2 alphas x 3 radii collapse to 4 (no weights); block 2: 3 radii
    assert grid.points == 12 + 3 and len(grid.cells) == 4 + 3
    assert {str(c.variant.radius) for c in grid.cells[4:]} == {"10", "30", "50%"}
    assert [dict(c.variant.params).get("alpha") for c in grid.cells[:2]] == [1.0, 4.0]


def test_profiles_are_an_axis_and_validity_is_per_profile(candide_path, tmp_path):
    setup = tmp_path / "setup.txt"
    text = paths.DEFAULT_SETUP.read_text().replace("controlpath=candide3.wfm", f"controlpath={candide_path}")
    setup.write_text(text)
    out = tmp_path / "takes"
    assert main(["sweep", "--setup", str(setup), "--profiles", "default,candide", "--algorithms",
                 "barycentrics2,pointdistance3,geometric", "--out", str(out), "--workers", "1"]) == 0
    rows = pq.read_table(out / "sweep.parquet").to_pylist()
    assert [r["profile"] for r in rows] == ["default"] * 3 + ["candide"] * 3
    validity = json.loads((out / "validity.json").read_text())
    assert set(validity["profiles"]) == {"default", "candide"} and validity["variants"] == 6
    assert validity["profiles"]["candide"]["roughness"]["lve_mm2"]["pooled"]["n"] == 3
    # pooled over both profiles, an algorithm on one head is another family than on the other
    assert set(validity["signals"]["roughness"]["lve_mm2"]["within"]) == {
        f"{p}/{a}" for p in ("default", "candide") for a in ("barycentrics2", "pointdistance3", "geometric")}


def test_opening_a_folder_without_a_sweep_is_a_one_line_error(tmp_path, capsys):
    assert main(["--sweep", str(tmp_path)]) == 2
    assert "sweep table not found" in capsys.readouterr().err


def test_the_study_file_is_a_sweep_file():
    from faceinspect.engine.study import read_study

    grid = expand_grid(parse_sweep(paths.STUDY_SETUP.read_text(), paths.STUDY_SETUP), read_setup(paths.DEFAULT_SETUP))
    study = read_study()
    assert len(grid.cells) == len(study) and grid.points == len(study)  # the 18 of the thesis, S and T
    assert [c.variant.algorithm for c in grid.cells] == [s.variant.algorithm for s in study]


# -- runs -----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    """The 12-cell grid in this process: the reference every executor must reproduce."""
    out = tmp_path_factory.mktemp("local")
    assert main(["sweep", *GRID, "--workers", "1", "--out", str(out)]) == 0
    return out, pq.read_table(out / "sweep.parquet").to_pylist()


def test_local_sweep_writes_every_table(local_sweep):
    out, rows = local_sweep
    assert len(rows) == 12 and tuple(rows[0]) == SWEEP_COLUMNS
    assert [r["radius"] for r in rows[:6]] == ["10", "10", "20", "20", "30", "30"]  # grid order
    for row in rows:
        assert all(row[n] is not None for n in NUMBERS) and row["seconds"] > 0
        assert row["worker"] == f"{socket.gethostname()}:{os.getpid()}"
        assert json.loads(row["params"])["local"] in (1.0, 2.0)
    labels = pq.read_table(out / "labels.parquet").to_pylist()
    assert len(labels) == 12 * 27 and {row["label"] for row in labels} >= {"pa", "ki", "du"}
    csv_lines = (out / "sweep.csv").read_text().splitlines()
    assert csv_lines[0] == ",".join(SWEEP_COLUMNS) and len(csv_lines) == 13
    validity = json.loads((out / "validity.json").read_text())
    assert validity["variants"] == 12
    for name in ("roughness", "lip_closure_mm", "jitter_mm_s2", "roughness_minus_truth"):
        test = validity["signals"][name]["lve_mm2"]["pooled"]
        assert test["n"] == validity["distinct_variants"] and -1 <= test["rho"] <= 1 and 0 < test["p_value"] <= 1
    assert (out / "validity.md").read_text().startswith("# Validity")
    assert len(list((out / "parts").glob("cells-*.parquet"))) == 1  # compacted


def test_rerun_skips_everything_and_keeps_the_table(local_sweep, tmp_path, capsys):
    out, rows = local_sweep
    assert main(["sweep", *GRID, "--workers", "1", "--out", str(out)]) == 0
    assert "skipping 12 cells finished earlier" in capsys.readouterr().out
    assert pq.read_table(out / "sweep.parquet").to_pylist() == rows
    other = tmp_path / "setup.txt"
    other.write_text(paths.DEFAULT_SETUP.read_text())
    assert main(["sweep", *GRID, "--out", str(out), "--setup", str(other)]) == 2  # another scene's folder
    assert "this folder holds a sweep of setup" in capsys.readouterr().err


def test_ctrl_c_keeps_finished_cells_and_the_rerun_skips_them(local_sweep, tmp_path):
    _, reference = local_sweep
    out = tmp_path / "interrupted"
    command = [sys.executable, "-m", "faceinspect", "sweep", *GRID, "--workers", "2", "--out", str(out)]
    # A child keeps an ignored SIGINT (a non-interactive shell's `cmd &`, nohup: how CI may start
    # us), and Python then never raises KeyboardInterrupt; a terminal's Ctrl+C reaches a sweep
    # whose SIGINT is at its default, so it is started that way.
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        proc = subprocess.Popen(command, env=env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True)
    finally:
        signal.signal(signal.SIGINT, inherited)
    deadline = time.monotonic() + 120
    while not list((out / "parts").glob("cells-*.parquet")) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)  # as Ctrl+C in a terminal: the whole process group
    printed, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, printed
    assert "interrupted:" in printed and "Traceback" not in printed
    kept = SweepStore(out).load()
    assert 0 < len(kept) < 12, printed
    again = subprocess.run(command, env=env(), capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stdout + again.stderr
    assert f"skipping {len(kept)} cells finished earlier" in again.stdout
    rows = pq.read_table(out / "sweep.parquet").to_pylist()
    assert [r["cell"] for r in rows] == [r["cell"] for r in reference]
    assert_same_numbers(rows, reference)
    for row in rows:  # the kept cells were not run again
        if row["cell"] in kept:
            assert (row["worker"], row["seconds"]) == (kept[row["cell"]]["worker"], kept[row["cell"]]["seconds"])


# -- a real Dask cluster ----------------------------------------------------------------------------
def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """``dask scheduler`` and ``dask worker`` subprocesses on 127.0.0.1."""

    def __init__(self, workers: int = 2):
        self.address = f"tcp://127.0.0.1:{free_port()}"
        dask = [sys.executable, "-m", "dask"]
        quiet: dict[str, Any] = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "env": env()}
        self.scheduler = subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", self.address.rsplit(":", 1)[1],
                                           "--no-dashboard"], **quiet)
        self.workers = [subprocess.Popen([*dask, "worker", self.address, "--nthreads", "1", "--no-dashboard",
                                          "--no-nanny", "--host", "127.0.0.1", "--name", f"w{i}"], **quiet)
                        for i in range(workers)]
        from distributed import Client

        with Client(self.address, timeout=60) as client:
            client.wait_for_workers(workers, timeout=120)
            info = client.scheduler_info()["workers"]
            self.worker_addresses = {info[a]["name"]: a for a in info}

    def kill_worker(self, name: str) -> None:
        process = self.workers[int(name[1:])]
        process.kill()
        process.wait(timeout=30)

    def close(self) -> None:
        for process in self.workers:  # nothing of theirs needs saving: no graceful retirement
            process.kill()
        self.scheduler.terminate()
        for process in [*self.workers, self.scheduler]:
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


@pytest.fixture
def cluster():
    c = Cluster(2)
    try:
        yield c
    finally:
        c.close()


def test_dask_cluster_gives_the_local_numbers_and_names_its_workers(cluster, local_sweep, tmp_path, capsys):
    _, reference = local_sweep
    out = tmp_path / "dask"
    assert main(["sweep", *GRID, "--scheduler", cluster.address, "--out", str(out)]) == 0
    assert f"running 12 cells on Dask cluster {cluster.address}" in capsys.readouterr().out
    rows = pq.read_table(out / "sweep.parquet").to_pylist()
    assert [r["cell"] for r in rows] == [r["cell"] for r in reference]
    assert_same_numbers(rows, reference)
    assert {r["worker"] for r in rows} == set(cluster.worker_addresses.values())  # both Dask workers ran cells


def test_a_worker_lost_mid_sweep_has_its_cells_run_elsewhere(cluster):
    grid = expand_grid([block(algorithms="barycentrics2,geometric", weights="distance", radii="8,12,16,24,32,40")],
                       read_setup(paths.DEFAULT_SETUP))
    assert len(grid.cells) == 12
    arrived, killed = [], None
    for outcome in run_cells(grid.cells, scheduler=cluster.address):
        assert isinstance(outcome, dict), outcome
        arrived.append(outcome)
        if killed is None:
            killed = "w0" if outcome["row"]["worker"] != cluster.worker_addresses["w0"] else "w1"
            cluster.kill_worker(killed)  # the other one is busy with a cell of its own
    assert sorted(o["cell"] for o in arrived) == sorted(c.key for c in grid.cells)
    survivor = cluster.worker_addresses["w1" if killed == "w0" else "w0"]
    assert arrived[-1]["row"]["worker"] == survivor


# -- the inspector on a sweep ---------------------------------------------------------------------
TMUX = ["tmux", "-L", f"faceinspect-test-{os.getpid()}", "-f", "/dev/null"]  # a server of our own


def screen_of(session: str) -> str:
    return subprocess.run([*TMUX, "capture-pane", "-p", "-t", session], capture_output=True, text=True).stdout


def wait_screen(session: str, text: str, timeout: float = 60.0, gone: bool = False) -> str:
    """The screen once ``text`` is on it (or, with ``gone``, once it is not)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        screen = screen_of(session)
        if (text in screen) != gone:
            return screen
        time.sleep(0.2)
    raise AssertionError(f"{text!r} never {'left' if gone else 'appeared'}; screen:\n{screen_of(session)}")


def test_the_inspector_opens_a_sweep_in_compare_in_a_real_terminal(local_sweep):
    out, rows = local_sweep
    session = f"faceinspect-sweep-{os.getpid()}"
    # the terminal gives the size: COLUMNS/LINES inherited from a test runner would override it
    command = f"cd {REPO} && env -u COLUMNS -u LINES PYTHONPATH={REPO} {sys.executable} -m faceinspect --sweep {out}"
    subprocess.run([*TMUX, "new-session", "-d", "-s", session, "-x", "120", "-y", "36", command], check=True)
    try:
        wait_screen(session, "surfaceoriented")
        screen = wait_screen(session, "local=1 n=1")
        assert "12 of 12 cells" in screen
        subprocess.run([*TMUX, "send-keys", "-t", session, "p", "Down", "p"], check=True)
        screen = wait_screen(session, "pin 1 − pin 2: pin 1 =")
        a, b = rows[0], rows[1]
        expected = f"{a['mean_roughness'] - b['mean_roughness']:+.4g}"
        assert any("mean_roughness" in line and line.rstrip().endswith(expected) for line in screen.splitlines()), screen
        subprocess.run([*TMUX, "send-keys", "-t", session, "/"], check=True)
        # Textual hands a key to the widget focused when the key arrives, and the focus moves only
        # once the table has taken the "/": text typed ahead of that goes to the table. The table's
        # own keys leave the footer when the filter input has the focus.
        wait_screen(session, "f filter by value", gone=True)
        subprocess.run([*TMUX, "send-keys", "-t", session, "radius=20", "Enter"], check=True)
        screen = wait_screen(session, "4 of 12 cells where radius=20")
        table_lines = [line for line in screen.splitlines()  # the cells' rows, right of the pickers
                       if re.match(r"\s+★?\s+(barycentrics2|surfaceoriented)\s", line.split("│", 1)[-1])]
        assert table_lines and all(" 20 " in line for line in table_lines)
    finally:
        subprocess.run([*TMUX, "kill-server"], capture_output=True)


@pytest.mark.asyncio
async def test_sweep_compare_sorts_by_a_header_click_and_filters_by_the_value_under_the_cursor(local_sweep):
    from textual.widgets import DataTable

    from faceinspect.tui.app import FaceInspectApp

    out, _ = local_sweep
    app = FaceInspectApp(sweep=out)
    async with app.run_test(size=(160, 40)) as pilot:
        table = app.query_one("#sweep-table", DataTable)
        await pilot.pause(0.2)
        columns = list(table.columns.values())
        index = [str(c.key.value) for c in columns].index("mean_roughness")
        x = sum(c.get_render_width(table) for c in columns[:index]) + 2
        await pilot.click("#sweep-table", offset=(x, 0))
        await pilot.pause(0.1)
        shown = [float(table.get_row_at(i)[index]) for i in range(table.row_count)]
        assert len(shown) == 12 and shown == sorted(shown)
        algorithm = [str(c.key.value) for c in table.columns.values()].index("algorithm")  # as the columns are now
        table.cursor_coordinate = Coordinate(0, algorithm)
        first = table.get_row_at(0)[algorithm]
        await pilot.press("f")
        await pilot.pause(0.1)
        assert table.row_count == 6 and all(table.get_row_at(i)[algorithm] == first for i in range(6))
        await pilot.press("escape")
        await pilot.pause(0.1)
        assert table.row_count == 12


def test_the_bench_sweeps_200_distinct_cells():
    from faceinspect.bench.sweep import SWEEP_CELLS, bench_cells

    cells = bench_cells(SWEEP_CELLS)
    assert len(cells) == 200 and len({c.key for c in cells}) == 200


@pytest.mark.asyncio
async def test_sweep_compare_sorts_from_the_keyboard_and_a_refused_filter_is_not_left_on_show(local_sweep):
    from textual.widgets import DataTable, Input
    from tui_helpers import recorded

    from faceinspect.tui.app import FaceInspectApp

    out, _ = local_sweep
    app = FaceInspectApp(sweep=out)
    seen = recorded(app)
    async with app.run_test(size=(160, 40)) as pilot:
        table = app.query_one("#sweep-table", DataTable)
        await pilot.pause(0.2)
        keys = [str(c.key.value) for c in table.columns.values()]
        index = keys.index("mean_roughness")
        table.cursor_coordinate = Coordinate(0, index)
        await pilot.press("s")  # by the column under the cursor, ascending
        labels = lambda: [str(c.label) for c in table.columns.values()]  # noqa: E731
        shown = lambda: [float(table.get_row_at(i)[index]) for i in range(table.row_count)]  # noqa: E731
        assert labels()[index].startswith("▲ ") and shown() == sorted(shown())  # the mark first: a narrow title keeps it
        await pilot.press("s")  # again: descending
        assert labels()[index].startswith("▼ ") and shown() == sorted(shown(), reverse=True)
        assert sum("▲" in t or "▼" in t for t in labels()) == 1
        field = app.query_one("#sweep-filter", Input)
        await pilot.press("slash", *"radius=20", "enter")
        assert table.row_count == 4
        await pilot.press("slash", "end", *" bogus", "enter")  # refused: red, the old filter's cells and the text to mend
        assert field.has_class("-invalid") and table.row_count == 4
        assert any("still showing radius=20" in m for m in seen)
        await pilot.press("tab")  # left unapplied: the applied filter is what the field shows
        assert field.value == "radius=20" and not field.has_class("-invalid") and table.row_count == 4


def _sweep_cli(tmp_path, *options: str, without_dask: bool = False) -> subprocess.CompletedProcess:
    hide = "import sys; sys.modules['distributed'] = None; " if without_dask else "import sys; "
    code = hide + "from faceinspect.cli.main import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, "sweep", "--out", str(tmp_path / "sweep"), "--algorithms",
                           "barycentrics1", *options], capture_output=True, text=True, timeout=300)


def test_a_malformed_scheduler_address_is_refused_where_the_option_is_read(tmp_path):
    # was: a clear error, then a traceback from distributed's Client.__del__ twenty seconds later
    done = _sweep_cli(tmp_path, "--scheduler", "nonsense")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "--scheduler: expected a Dask scheduler address tcp://HOST:PORT" in done.stderr


def test_without_dask_the_scheduler_says_how_to_install_it(tmp_path):
    # was: ModuleNotFoundError, exit 70
    done = _sweep_cli(tmp_path, "--scheduler", "tcp://127.0.0.1:1", without_dask=True)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "pip install 'faceinspect[dask]'" in done.stderr


def test_a_closed_port_says_what_it_waited_for():
    from faceinspect.engine.sweep import dask_client

    with pytest.raises(InputError, match=r"no Dask scheduler answered at tcp://127\.0\.0\.1:1 within 0\.5 s"):
        dask_client("tcp://127.0.0.1:1", timeout=0.5)


def test_a_sweep_of_over_a_thousand_cells_asks_for_yes_with_its_estimate(tmp_path):
    # was: a 10,000-cell sweep started on one process with no estimate and no warning
    epsilons = ",".join(str(i) for i in range(1, 1002))
    done = _sweep_cli(tmp_path, "--param", f"epsilon={epsilons}", "--algorithms", "rbf", "--param", "kernel=gaussian",
                      "--workers", "1")
    assert done.returncode == 2, done.stderr
    assert "1001 cells, about" in done.stderr and "run again with --yes" in done.stderr
    assert not (tmp_path / "sweep" / "sweep.parquet").exists()


SLOW_GRID = ("--algorithms", "barycentrics2", "--weights", "distance", "--radii", "10,20,30", "--workers", "1")


def _sweep_args(tmp_path, *options: str):
    from faceinspect.cli.main import build_parser

    return build_parser().parse_args(["sweep", "--out", str(tmp_path / "sweep"), *options])


def _clock(seconds_per_reading: float):
    """A clock each reading of which is ``seconds_per_reading`` after the one before: what a
    cell costs is then fixed, not the machine's."""
    readings = itertools.count()
    return lambda: next(readings) * seconds_per_reading


def _counted_runs(monkeypatch) -> tuple[list[str], list[list[str]]]:
    """The keys of the cells run, each time one is run, and the cells given to each executor."""
    from faceinspect.engine import sweep

    runs: list[str] = []
    given: list[list[str]] = []
    run_cell, run_cells = sweep.run_cell, sweep.run_cells

    def counted_cell(cell):
        runs.append(cell.key)
        return run_cell(cell)

    def counted_cells(cells, *args, **kwargs):
        given.append([c.key for c in cells])
        return run_cells(cells, *args, **kwargs)

    monkeypatch.setattr(sweep, "run_cell", counted_cell)
    monkeypatch.setattr(sweep, "run_cells", counted_cells)
    return runs, given


def test_the_estimate_is_the_first_cells_time_by_the_cells_over_the_workers():
    from faceinspect.cli.sweep import size_refusal

    # the case: 1,000 cells of 3 s on 2 workers is 25 minutes, which started unasked
    assert "1000 cells, about 25 min on 2 local processes" in str(size_refusal(1000, 3.0, 2, "2 local processes"))
    assert "1001 cells" in str(size_refusal(1001, 0.01, 8, "8 local processes"))
    assert size_refusal(999, 1.0, 2, "2 local processes") is None  # 8 minutes
    assert size_refusal(20, 60.0, 2, "2 local processes") is None and size_refusal(21, 60.0, 2, "x") is not None


def test_a_sweep_of_slow_cells_under_the_cell_limit_asks_and_keeps_its_first_cell(tmp_path, monkeypatch):
    # was: under 1,000 cells a sweep was timed only if it could pass 10 minutes at 0.5 s a cell,
    # so 3 cells of 5 minutes each started unasked; and a timed cell was run again by the pool
    from faceinspect.cli import sweep

    runs, given = _counted_runs(monkeypatch)
    with pytest.raises(InputError, match=r"3 cells, about 15 min on this process \(3e\+02 s for the first\): .*"
                                         r"run again with --yes to start it \(the first cell is kept\)"):
        sweep.run(_sweep_args(tmp_path, *SLOW_GRID), clock=_clock(300.0))
    assert len(runs) == 1 and given == [runs]  # timed alone
    assert sweep.run(_sweep_args(tmp_path, *SLOW_GRID, "--yes")) == 0
    assert len(runs) == len(set(runs)) == 3 and given[1] == runs[1:]  # resumed: the kept cell is not run again
    assert len(pq.read_table(tmp_path / "sweep" / "sweep.parquet")) == 3


def test_the_timed_first_cell_is_the_sweeps_first_and_is_not_run_again(tmp_path, monkeypatch, capsys):
    from faceinspect.cli import sweep

    runs, given = _counted_runs(monkeypatch)
    assert sweep.run(_sweep_args(tmp_path, *SLOW_GRID), clock=_clock(1.0)) == 0
    assert "the first cell took 1 s: about 0 min for all 3" in capsys.readouterr().out
    assert len(runs) == len(set(runs)) == 3
    assert given == [runs[:1], runs[1:]]  # the first alone, then the others
    assert set(pq.read_table(tmp_path / "sweep" / "sweep.parquet").column("cell").to_pylist()) == set(runs)


def test_ctrl_c_while_the_first_cell_is_timed_is_the_sweeps_interrupt(tmp_path, monkeypatch, capsys):
    # was: the timed first cell ran outside the sweep's Ctrl+C handling, so an interrupt there
    # printed only "faceinspect: interrupted" (seen once on a loaded machine)
    from faceinspect.cli import sweep
    from faceinspect.engine import sweep as engine_sweep

    def interrupted_cell(cell):
        raise KeyboardInterrupt

    monkeypatch.setattr(engine_sweep, "run_cell", interrupted_cell)
    assert sweep.run(_sweep_args(tmp_path, *SLOW_GRID), clock=_clock(1.0)) == 130
    assert "interrupted: 0 of 3 cells are kept; run the same command again to finish" in capsys.readouterr().out


def test_ctrl_c_just_after_the_first_cell_is_kept_reports_it_and_the_rerun_skips_it(tmp_path, monkeypatch, capsys):
    # the moment of the failure seen: the first cell's part written, the pool not yet started
    from faceinspect.cli import sweep

    flush = SweepStore.flush
    calls = itertools.count()

    def flush_then_ctrl_c(self):
        flush(self)
        if next(calls) == 0:
            raise KeyboardInterrupt

    monkeypatch.setattr(SweepStore, "flush", flush_then_ctrl_c)
    runs, given = _counted_runs(monkeypatch)
    assert sweep.run(_sweep_args(tmp_path, *SLOW_GRID), clock=_clock(1.0)) == 130
    assert "interrupted: 1 of 3 cells are kept" in capsys.readouterr().out
    assert len(runs) == 1 and given == [runs]  # the pool never started
    assert sweep.run(_sweep_args(tmp_path, *SLOW_GRID)) == 0
    assert "skipping 1 cells finished earlier" in capsys.readouterr().out
    assert len(runs) == len(set(runs)) == 3
