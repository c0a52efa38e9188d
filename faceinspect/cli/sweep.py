"""``faceinspect sweep``: every cell of a grid of variants x parameters x profiles, on a local
process pool or a Dask cluster, resumable, into Parquet and CSV (see docs/sweeps.md)."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from faceinspect.cli.options import workers_count

if TYPE_CHECKING:
    from rich.console import Console

    from faceinspect.engine.sweep import Cell, CellFailed
    from faceinspect.reports.sweep_store import SweepStore

    Outcome = dict[str, Any] | CellFailed

EXIT_INTERRUPTED = 130
EXIT_CELLS_FAILED = 1


SCHEDULER_SCHEMES = ("tcp", "tls")
# A sweep beyond either needs --yes: a typo in a comma list should not start days of work.
CONFIRM_CELLS = 1000
CONFIRM_MINUTES = 10


def scheduler_address(text: str) -> str:
    """``--scheduler``: a Dask scheduler's address, ``tcp://HOST:PORT`` (or ``tls://``); checked
    here, as Dask's own Client left a traceback behind for a malformed one."""
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(text)
        port = parts.port
    except ValueError:
        port = None
        parts = urlsplit("")
    if parts.scheme not in SCHEDULER_SCHEMES or not parts.hostname or port is None or not 0 < port < 65536:
        raise argparse.ArgumentTypeError(f"expected a Dask scheduler address tcp://HOST:PORT (as 'dask scheduler' "
                                         f"prints it), got {text!r}")
    return text


def timed_first_cell(cell: Cell, client: Any = None, clock: Callable[[], float] = time.perf_counter) -> tuple[Outcome, float]:
    """Run ``cell`` alone and time it, scene loading included (so an estimate from it errs
    long): here, or on the Dask cluster of ``client``. Its outcome (a failure too) is the
    sweep's first, kept like any other."""
    from faceinspect.engine.sweep import run_cells

    start = clock()
    outcomes = run_cells([cell], 1, client)
    try:
        outcome = next(outcomes)
    finally:
        outcomes.close()
    return outcome, clock() - start


def cluster_threads(client: Any) -> int:
    """How many cells a Dask cluster runs at once: its workers' threads."""
    return max(1, sum(client.nthreads().values()))


def size_refusal(cells: int, seconds_per_cell: float, workers: int, where: str) -> str | None:
    """Why a sweep of ``cells`` cells, one taking ``seconds_per_cell`` on each of ``workers``,
    needs --yes (more than CONFIRM_CELLS cells or CONFIRM_MINUTES minutes); None when it does not."""
    minutes = seconds_per_cell * cells / max(workers, 1) / 60
    if cells <= CONFIRM_CELLS and minutes <= CONFIRM_MINUTES:
        return None
    return (f"{cells} cells, about {minutes:.0f} min on {where} ({seconds_per_cell:.2g} s for the first): "
            f"more than {CONFIRM_CELLS} cells or {CONFIRM_MINUTES} min; run again with --yes to start it")


def first_cell_confirmed(todo: list[Cell], at_once: int, where: str, store: SweepStore, client: Any,
                         clock: Callable[[], float], console: Console) -> list[CellFailed]:
    """Unless the sweep lasts one cell anyway (no more of them than run at once), run the first
    of ``todo`` alone, take it out of ``todo`` and keep its outcome in ``store`` (a failure is
    returned); an InputError with the estimate when the sweep needs --yes (``size_refusal``)."""
    from faceinspect.engine.sweep import CellFailed
    from faceinspect.errors import InputError

    if len(todo) <= at_once:
        return []
    cells = len(todo)
    outcome, seconds = timed_first_cell(todo.pop(0), client, clock)
    failures = []
    if isinstance(outcome, CellFailed):
        failures.append(outcome)
    else:
        store.add(outcome)
        store.flush()  # kept: a sweep run again after a refusal does not run it again
    refusal = size_refusal(cells, seconds, at_once, where)
    if refusal is not None:
        kept = f"the first failed: {failures[0]}" if failures else "the first cell is kept"
        raise InputError(None, None, f"{refusal} ({kept})")
    console.print(f"the first cell took {seconds:.2g} s: about {seconds * cells / at_once / 60:.0f} min for all {cells}")
    return failures


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help="run a grid of variants x parameters x profiles (locally or on a Dask cluster) into Parquet")
    p.add_argument("--setup", type=Path, help="setup file (default: the embedded setups/setup.txt)")
    p.add_argument("--profiles", help="comma list of profiles (default: the setup's default profile)")
    p.add_argument("--control", type=Path, help="control mesh .wfm overriding every profile's controlpath")
    p.add_argument("--algorithms", help="comma list of algorithms (default: each profile's interpolation)")
    p.add_argument("--weights", help="comma list of weight systems: none, distance, planarbones")
    p.add_argument("--radii", help="comma list of radii: head units or N%% of the element's longest edge")
    p.add_argument("--discontinuity", help="comma list of: geodesic, mask, none")
    p.add_argument("--param", action="append", default=[], metavar="NAME=V1,V2",
                   help="an algorithm parameter and its values, repeatable (e.g. --param local=1,2,4)")
    p.add_argument("--file", type=Path, metavar="SWEEP.txt",
                   help="sweep file: key=value blocks whose values may be comma lists; the options fill what a block leaves out")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="folder for sweep.parquet, sweep.csv, labels.parquet, frames.parquet, validity.json (re-running resumes)")
    p.add_argument("--workers", type=workers_count, default=None,
                   help="local processes (default: one per core; 1 runs in this process)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", type=scheduler_address,
                   help="run on the Dask cluster of this scheduler instead")
    p.add_argument("--yes", action="store_true",
                   help=f"run a sweep of more than {CONFIRM_CELLS} cells or {CONFIRM_MINUTES} minutes without asking")


def options_block(args: argparse.Namespace):
    from faceinspect.errors import InputError
    from faceinspect.io.sweep import SweepBlock, split_list

    block = SweepBlock()
    for axis, value in (("profiles", args.profiles), ("algorithms", args.algorithms), ("weights", args.weights),
                        ("radii", args.radii), ("discontinuity", args.discontinuity)):
        if value is not None:
            values = split_list(value)
            if not values:
                raise InputError(None, None, f"--{axis}: expected a comma list, got {value!r}")
            block.values[axis] = values
    for pair in args.param:
        name, sep, value = pair.partition("=")
        name = name.strip()
        if not sep or not name or not split_list(value):
            raise InputError(None, None, f"--param: expected NAME=V1,V2,..., got {pair!r}")
        if name in block.values:
            raise InputError(None, None, f"--param: {name} given twice")
        block.values[name] = split_list(value)
    return block


def sweep_blocks(args: argparse.Namespace) -> list:
    """The file's blocks with the options filling what each leaves out, or the options alone."""
    from faceinspect.io.sweep import read_sweep

    options = options_block(args)
    if args.file is None:
        return [options]
    blocks = read_sweep(args.file)
    for block in blocks:
        for key, values in options.values.items():
            block.values.setdefault(key, values)
    return blocks


def run(args: argparse.Namespace, clock: Callable[[], float] = time.perf_counter) -> int:
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        ProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.text import Text

    from faceinspect import paths
    from faceinspect.algorithms import unknown_algorithm
    from faceinspect.engine.processes import capped_workers
    from faceinspect.engine.sweep import CellFailed, expand_grid, run_cells
    from faceinspect.errors import InputError
    from faceinspect.io.setup import read_setup
    from faceinspect.reports.sweep_store import SweepStore
    from faceinspect.reports.validity import validity_lines

    if args.workers is not None and args.scheduler:
        raise InputError(None, None, "--workers and --scheduler: give one (a cluster has its own workers)")
    setup = read_setup(args.setup or paths.DEFAULT_SETUP)
    grid = expand_grid(sweep_blocks(args), setup, args.control)
    if not grid.cells and grid.not_installed:
        raise InputError(args.file, None, "the grid has no cell to run: " + unknown_algorithm(grid.not_installed[0]))
    console = Console()
    store = SweepStore(args.out)
    store.claim(grid.cells[0].setup, grid.cells[0].control)
    finished = store.load()
    for path, reason in store.dropped:
        console.print(f"set aside a damaged part, its cells run again: {path}: {reason}", soft_wrap=True, markup=False)
    todo = [c for c in grid.cells if c.key not in finished]
    done = len(grid.cells) - len(todo)
    first, *left_out = grid.notes()
    console.print("sweep: " + first)
    for note in left_out:
        console.print("  " + note)
    for name in grid.not_installed:
        console.print(f"not run, not installed: {unknown_algorithm(name)}", soft_wrap=True, markup=False)
    if done:
        console.print(f"skipping {done} cells finished earlier in {args.out}")

    workers, capped = capped_workers(args.workers, len(todo))
    if capped:
        console.print(f"note: {capped}")
    where = f"Dask cluster {args.scheduler}" if args.scheduler else (
        "this process" if workers <= 1 else f"{workers} local processes")
    client = None
    if args.scheduler:
        from faceinspect.engine.sweep import CONNECT_TIMEOUT_S, dask_client

        console.print(f"connecting to the Dask scheduler at {args.scheduler} (waiting up to {CONNECT_TIMEOUT_S:g} s "
                      "for it to answer)")
        client = dask_client(args.scheduler)
    at_once = workers if client is None else cluster_threads(client)
    cells = len(todo)

    class Rate(ProgressColumn):
        def render(self, task) -> Text:
            speed = task.finished_speed or task.speed
            return Text("" if speed is None else f"{speed:.2f} cells/s", style="cyan")

    # One interrupt handler from the timed first cell to the last: a Ctrl+C at any moment in
    # between keeps what finished and says so (a refusal, an InputError, leaves the same way
    # without the tables).
    interrupted = False
    failures: list[CellFailed] = []
    outcomes = None
    try:
        if not args.yes:
            failures = first_cell_confirmed(todo, at_once, where, store, client, clock, console)
        console.print(f"running {cells} cells on {where}")
        outcomes = run_cells(todo, workers, client)
        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), Rate(),
                      TextColumn("ETA"), TimeRemainingColumn(), TimeElapsedColumn(), console=console,
                      auto_refresh=False) as bar:  # no refresh thread: the pool may fork
            task = bar.add_task("cells", total=cells, completed=cells - len(todo))  # the first, timed, is done
            bar.refresh()
            for outcome in outcomes:
                if isinstance(outcome, CellFailed):
                    failures.append(outcome)
                else:
                    store.add(outcome)
                bar.advance(task)
                bar.refresh()
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if outcomes is not None:
            outcomes.close()
        store.flush()
        if client is not None:  # refused or interrupted too: nothing more runs on the cluster
            client.close()
    rows, report = store.write_tables(grid.cells)
    out = args.out
    console.print(f"{len(rows)} of {len(grid.cells)} cells in {out / 'sweep.parquet'}, {out / 'sweep.csv'}, "
                  f"{out / 'labels.parquet'}, {out / 'frames.parquet'}; {out / 'validity.json'}")
    console.print("does roughness rank the cells by the true error? (Spearman across cells)")
    for line in validity_lines(report):
        console.print("  " + line)
    for failure in failures[:5]:
        console.print(f"[red]failed[/red] {failure}")
    if len(failures) > 5:
        console.print(f"[red]… and {len(failures) - 5} more failed cells[/red]")
    if interrupted:
        console.print(f"interrupted: {len(rows)} of {len(grid.cells)} cells are kept; run the same command again to finish")
        return EXIT_INTERRUPTED
    if failures:
        console.print(f"{len(failures)} cells failed; running the same command again retries them")
        return EXIT_CELLS_FAILED
    return 0
