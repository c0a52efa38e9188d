"""Counts a user types and numbers a variant computes (issue 27): workers are capped at the cores
and tasks, and a variant whose numbers are not finite is refused at its first chunk of frames,
so no study table or ranking ever holds a NaN."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys

import pyarrow.parquet as pq
import pytest

from faceinspect import paths
from faceinspect.engine.loading import load_scene
from faceinspect.engine.processes import capped_workers
from faceinspect.engine.run import Engine, NonFiniteRun
from faceinspect.engine.study import read_study, run_study

HUGE_EPSILON = "name=X\nvariant=rbf, epsilon beyond its arithmetic\ninterpolation=rbf\nkernel=multiquadric\nepsilon=1e308\n"


def test_workers_are_capped_at_the_cores_and_the_tasks_with_a_note():
    cores = os.cpu_count() or 1
    assert capped_workers(None, 100) == (min(100, cores), None)
    assert capped_workers(1, 100) == (1, None)
    workers, note = capped_workers(1000, 3)
    assert workers == min(3, cores) and note is not None and "--workers 1000: using" in note


def test_a_variant_of_non_finite_numbers_is_refused_at_its_first_chunk(tmp_path):
    # was: study wrote nan into lve, lve_mm, mve, aperture_ratio and control_residual, exit 0
    study_file = tmp_path / "study.txt"
    study_file.write_text(HUGE_EPSILON)
    (variant,) = read_study(study_file)
    engine = Engine(load_scene(paths.DEFAULT_SETUP), chunk=32)
    assert engine.scene.n_frames > 2 * engine.chunk
    done: list[float] = []
    with pytest.raises(NonFiniteRun, match=r"epsilon=1e\+308.*not finite from frame 0"):
        engine.run(variant.variant, progress=lambda fraction, _: done.append(fraction))
    assert done == [0.0]  # refused before any chunk was reported done
    with pytest.raises(NonFiniteRun):
        run_study(variants=[variant], workers=1)


def test_the_study_cli_refuses_it_with_one_line_and_writes_no_csv(tmp_path):
    study_file = tmp_path / "study.txt"
    study_file.write_text(HUGE_EPSILON)
    done = subprocess.run([sys.executable, "-m", "faceinspect", "study", "--variants", str(study_file), "--workers", "1000",
                           "--csv", str(tmp_path / "study.csv")], capture_output=True, text=True, timeout=600)
    assert done.returncode != 0 and not (tmp_path / "study.csv").exists()
    assert "not finite" in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert f"--workers 1000: using 1 (at most one per core, {os.cpu_count()}, and per task, 1)" in done.stdout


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
    from faceinspect.errors import InputError

    with pytest.raises(InputError, match=r"no Dask scheduler answered at tcp://127\.0\.0\.1:1 within 0\.5 s"):
        dask_client("tcp://127.0.0.1:1", timeout=0.5)


def test_rings_beyond_the_head_are_an_error_on_the_profile_line(tmp_path):
    # was: rings=1000000000 ran for months (about 9 ms a ring)
    from faceinspect.errors import InputError

    setup = tmp_path / "s.txt"
    setup.write_text("name=t\ndefault=1\nrings=1000000000\n")
    with pytest.raises(InputError, match=r"s\.txt:3: rings: expected at most \d+ on this head") as caught:
        load_scene(setup)
    across = int(str(caught.value).split("at most ")[1].split()[0])
    setup.write_text(f"name=t\ndefault=1\nrings={across}\n")
    assert load_scene(setup).rings == across


@pytest.mark.parametrize(("line", "expected"), [
    ("scale=1e-300", r"scale=1e-300 makes the head 0 mm across; expected 1 to"),  # was an internal error
    ("lipvertices=99999999999999999999999 3", r"s\.txt:3: lipvertices: expected"),  # was an overflow
    ("rings=99999999999999999999999", r"s\.txt:3: rings: expected"),
])
def test_typed_counts_and_scales_beyond_their_bounds_are_errors(tmp_path, line, expected):
    from faceinspect.errors import InputError

    setup = tmp_path / "s.txt"
    setup.write_text(f"name=t\ndefault=1\n{line}\n")
    with pytest.raises(InputError, match=expected):
        load_scene(setup)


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
    from faceinspect.errors import InputError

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


def test_a_picture_beyond_the_pixel_budget_is_refused_before_any_work():
    from faceinspect.cli.options import MAX_PICTURE_PIXELS, parse_size
    from faceinspect.errors import InputError

    assert parse_size("8192x2048") == (8192, 2048) and MAX_PICTURE_PIXELS >= 8192 * 2048
    with pytest.raises(InputError, match=r"--size: expected at most 16,777,216 pixels"):
        parse_size("8192x8192")


def test_a_strip_beyond_its_pixel_budget_is_refused_before_it_renders(tmp_path, monkeypatch, capsys):
    # was: only each panel was held to the picture's budget, so a strip of many panels at
    # 4096x4096 (16.7 Mpx each) was rendered, however many there were
    from faceinspect.cli.main import main
    from faceinspect.cli.options import MAX_PICTURE_PIXELS, MAX_STRIP_PIXELS, check_strip_pixels
    from faceinspect.errors import InputError
    from faceinspect.render import snapshot

    assert MAX_STRIP_PIXELS == 4 * MAX_PICTURE_PIXELS == 67_108_864
    check_strip_pixels(4, (4096, 4096))
    check_strip_pixels(27, (1536, 1536))  # every study letter and the truth, three times the default size
    with pytest.raises(InputError, match=r"expected a strip of at most 67,108,864 pixels \(its panels together\), "
                                         r"got 5 panels of 4096x4096 \(83,886,080\)"):
        check_strip_pixels(5, (4096, 4096))

    def rendered(*args, **kwargs):
        raise AssertionError("the strip was rendered")

    monkeypatch.setattr(snapshot, "render_strip", rendered)
    out = tmp_path / "strip.png"
    assert main(["strip", "--variants", "A,B,C,D,E", "--size", "4096x4096", "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert "expected a strip of at most 67,108,864 pixels" in error and len(error.strip().splitlines()) == 1, error
    assert not out.exists()
