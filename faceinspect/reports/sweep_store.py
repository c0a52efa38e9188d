"""A sweep's output folder: resumable parts, the tables, and ``validity.json``.

``DIR/parts/`` holds what has finished, in sets of Parquet files (``labels-X`` and ``frames-X``
written before ``cells-X``, each atomically): a cell counts as finished once its ``cells`` part
exists, so an interrupted sweep loses at most the cells it had not written yet. At the end the
parts become ``DIR/sweep.parquet`` and ``DIR/sweep.csv`` (one row per cell, in grid order),
``DIR/labels.parquet`` (one row per cell and label), ``DIR/frames.parquet`` (one row per cell
and frame) and ``DIR/validity.json``, and are compacted into one set. Those tables are one set
too (``DIR/tables/``, swapped into place whole; the names in ``DIR`` link to it:
:func:`write_table_set`). ``DIR/manifest.json`` records the setup and control mesh the cells
were run with, so cells of another scene are never mixed in.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from faceinspect.engine.sweep import Cell
from faceinspect.errors import InputError
from faceinspect.io.atomic import TEMP_MARK, atomic_output, output_error, write_text_atomic
from faceinspect.io.folders import write_folder_set
from faceinspect.io.validate import read_json_object
from faceinspect.reports.exports import format_csv
from faceinspect.reports.sweep_tables import (
    FRAME_SCHEMA,
    LABEL_SCHEMA,
    SWEEP_COLUMNS,
    SWEEP_SCHEMA,
    Series,
    frames_table,
    series_by_cell,
    sweep_validity_report,
)
from faceinspect.reports.validity import validity_markdown

TABLE_FILES = ("sweep.parquet", "sweep.csv", "labels.parquet", "frames.parquet", "validity.json", "validity.md")
TABLES = "tables"  # the folder holding the current set of TABLE_FILES (write_table_set)


def _table(rows: list[dict[str, Any]], schema: pa.Schema) -> pa.Table:
    return pa.Table.from_pylist([{name: row.get(name) for name in schema.names} for row in rows], schema=schema)


def write_parquet_atomic(path: Path, table: pa.Table) -> None:
    with atomic_output(path) as tmp:
        pq.write_table(table, tmp)


class SweepStore:
    """The parts of one sweep folder: what has finished, and new outcomes as they arrive."""

    def __init__(self, folder: Path | str, flush_seconds: float = 1.0, flush_cells: int = 64):
        self.folder = Path(folder)
        self.parts = self.folder / "parts"
        self.flush_seconds, self.flush_cells = flush_seconds, flush_cells
        self.pending: list[dict[str, Any]] = []
        self.last_flush = time.monotonic()
        self.rows: dict[str, dict[str, Any]] = {}
        self.labels: dict[str, list[dict[str, Any]]] = {}
        self.frames: dict[str, Series] = {}
        self.dropped: list[tuple[Path, str]] = []  # damaged parts set aside by load(), and why

    # -- the scene the cells belong to ------------------------------------------------------
    def claim(self, setup: str, control: str | None) -> None:
        """Record (or check) which setup and control mesh this folder's cells were run with."""
        manifest = self.folder / "manifest.json"
        mine = {"setup": setup, "control": control}
        if manifest.is_file():
            theirs = read_manifest(manifest)
            if {k: theirs.get(k) for k in mine} != mine:
                raise InputError(manifest, None, f"this folder holds a sweep of setup {theirs.get('setup')} with control "
                                 f"{theirs.get('control') or 'from the profiles'}; use another --out for {setup}")
            return
        foreign = self._foreign_entries()
        if foreign:
            more = f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
            raise InputError(self.folder, None, "expected a new or empty folder for the sweep (or an earlier sweep's), "
                             f"this one holds {', '.join(foreign[:3])}{more}")
        write_text_atomic(manifest, json.dumps(mine, indent=2) + "\n")

    def _foreign_entries(self) -> list[str]:
        """What ``folder`` holds that no sweep writes (a sweep killed before its manifest has
        at most its own temporaries there)."""
        if not self.folder.is_dir():
            if self.folder.exists() or self.folder.is_symlink():
                raise InputError(self.folder, None, "expected a folder for the sweep, found a file")
            return []
        return sorted(e.name for e in self.folder.iterdir() if not e.name.startswith(".manifest."))

    # -- reading ------------------------------------------------------------------------------
    def load(self) -> dict[str, dict[str, Any]]:
        """Finished cells (key -> row) from every complete part; later parts win. A part
        without its frames (a sweep of an earlier version) is not complete: its cells run again.
        A part that is not what this version writes (unreadable, other columns or types, a
        number that is not finite, a row without its cell) is set aside as ``damaged-<name>``
        with the rest of its set, and listed in ``dropped`` with the reason: its cells run again."""
        self.rows.clear()
        self.labels.clear()
        self.frames.clear()
        self.dropped = []
        if not self.parts.is_dir():
            return self.rows
        for cells_part in sorted(self.parts.glob("cells-*.parquet")):
            labels_part = cells_part.with_name("labels-" + cells_part.name[len("cells-"):])
            frames_part = cells_part.with_name("frames-" + cells_part.name[len("cells-"):])
            if not frames_part.is_file():
                continue
            try:
                rows = read_part(cells_part, SWEEP_SCHEMA).to_pylist()
                labels = read_part(labels_part, LABEL_SCHEMA).to_pylist() if labels_part.exists() else []
                frames = series_by_cell(read_part(frames_part, FRAME_SCHEMA))
            except DamagedPart as exc:
                self.dropped.append((exc.path, exc.reason))
                for path in (cells_part, labels_part, frames_part):
                    if path.exists():
                        os.replace(path, path.with_name("damaged-" + path.name))
                continue
            by_cell: dict[str, list[dict[str, Any]]] = {}
            for entry in labels:
                by_cell.setdefault(entry["cell"], []).append(entry)
            for row in rows:
                self.rows[row["cell"]] = row
                self.labels[row["cell"]] = by_cell.get(row["cell"], [])
                self.frames[row["cell"]] = frames.get(row["cell"], {})
        return self.rows

    # -- writing ------------------------------------------------------------------------------
    def add(self, outcome: dict[str, Any]) -> None:
        self.pending.append(outcome)
        if len(self.pending) >= self.flush_cells or time.monotonic() - self.last_flush >= self.flush_seconds:
            self.flush()

    def flush(self) -> None:
        """Write the pending outcomes as one part pair; they stay pending until both are written."""
        if not self.pending:
            return
        self._write_part(self.pending)
        for outcome in self.pending:
            self.rows[outcome["cell"]] = outcome["row"]
            self.labels[outcome["cell"]] = outcome["labels"]
            self.frames[outcome["cell"]] = outcome["frames"]
        self.pending = []
        self.last_flush = time.monotonic()

    def _write_part(self, outcomes: list[dict[str, Any]]) -> list[Path]:
        stem = f"{time.time_ns():020d}-{os.getpid()}"
        labels = [entry for o in outcomes for entry in o["labels"]]
        labels_path = self.parts / f"labels-{stem}.parquet"
        frames_path = self.parts / f"frames-{stem}.parquet"
        cells_path = self.parts / f"cells-{stem}.parquet"
        write_parquet_atomic(labels_path, _table(labels, LABEL_SCHEMA))
        write_parquet_atomic(frames_path, frames_table([(o["cell"], o["frames"]) for o in outcomes]))
        write_parquet_atomic(cells_path, _table([o["row"] for o in outcomes], SWEEP_SCHEMA))
        return [labels_path, frames_path, cells_path]

    def compact(self) -> None:
        """Replace every part by one set (labels, frames, cells) holding all finished cells."""
        old = sorted(p for kind in ("cells", "labels", "frames") for p in self.parts.glob(f"{kind}-*.parquet"))  # not damaged-*
        if len(old) <= 3:
            return
        outcomes = [{"cell": k, "row": row, "labels": self.labels.get(k, []), "frames": self.frames.get(k, {})}
                    for k, row in self.rows.items()]
        kept = self._write_part(outcomes)
        for path in old:
            if path not in kept:
                path.unlink(missing_ok=True)

    def write_tables(self, cells: list[Cell]) -> tuple[list[dict[str, Any]], dict[str, Any]]:
        """``sweep.parquet``, ``sweep.csv``, ``labels.parquet``, ``frames.parquet`` and
        ``validity.json`` for the finished cells of ``cells``, in their order, as one set
        (:func:`write_table_set`). Returns the rows and the validity report."""
        self.flush()
        rows = [self.rows[c.key] for c in cells if c.key in self.rows]
        labels = [entry for c in cells if c.key in self.rows for entry in self.labels.get(c.key, [])]
        frames = {c.key: self.frames.get(c.key, {}) for c in cells if c.key in self.rows}
        report = sweep_validity_report(rows, labels, str(self.folder), frames)
        write_table_set(self.folder, {
            "sweep.parquet": parquet_bytes(_table(rows, SWEEP_SCHEMA)),
            "sweep.csv": format_csv([{k: row.get(k) for k in SWEEP_COLUMNS} for row in rows]) or ",".join(SWEEP_COLUMNS) + "\n",
            "labels.parquet": parquet_bytes(_table(labels, LABEL_SCHEMA)),
            "frames.parquet": parquet_bytes(frames_table(list(frames.items()))),
            "validity.json": json.dumps(report, indent=2, allow_nan=False) + "\n",
            "validity.md": validity_markdown(report),
        })
        self.compact()
        return rows, report


def parquet_bytes(table: pa.Table) -> bytes:
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    return sink.getvalue().to_pybytes()


def write_table_set(folder: Path, files: dict[str, str | bytes]) -> None:
    """The sweep's tables as one set: a reader of ``folder`` finds all of ``files`` from one
    write, or none of them, whenever this process is killed.

    The set is the folder ``folder/tables``, written beside and swapped into place by
    ``write_folder_set`` (one ``rename``); ``folder/<name>`` is a relative link to
    ``tables/<name>``, so readers keep their paths. The links are made before the set's first
    swap: until then they lead nowhere and the set is absent as a whole. (A folder written by
    an earlier version, its files in place, is read as a whole old set, then as one file of the
    old and new sets mixed while the links replace them, never as a partial one.) Where links
    cannot be made (Windows without the privilege) each file is replaced on its own,
    atomically but not as a set."""
    tables = folder / TABLES
    # a folder of an earlier version holds the files themselves: its set stays whole while
    # each file gives way to its link, and the new set is there first
    earlier = any((folder / name).exists() and not (folder / name).is_symlink() for name in files)
    swapped = tables.is_dir() or earlier
    if swapped:
        write_folder_set(tables, files, overwrite=True)
    linked = all(_link(folder / name, f"{TABLES}/{name}") for name in files)
    if not swapped:
        write_folder_set(tables, files, overwrite=True)
    if not linked:
        for name, content in files.items():
            with atomic_output(folder / name) as tmp:
                tmp.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))


def _link(path: Path, target: str) -> bool:
    """Make ``path`` a symbolic link to ``target`` (replacing what is there in one rename);
    False where the system refuses links."""
    if path.is_symlink() and os.readlink(path) == target:
        return True
    temporary = path.with_name(f".{path.stem}.{TEMP_MARK}{os.getpid()}-link")
    try:
        temporary.unlink(missing_ok=True)
        os.symlink(target, temporary)
    except (OSError, NotImplementedError):
        return False
    try:
        os.replace(temporary, path)
    except OSError as exc:
        temporary.unlink(missing_ok=True)
        raise output_error(path, exc) from None
    return True


def read_manifest(path: Path) -> dict[str, Any]:
    """``manifest.json``: an object whose ``setup`` is a path and ``control`` a path or null."""
    manifest = read_json_object(path, "sweep's manifest")
    if not isinstance(manifest.get("setup"), str) or not isinstance(manifest.get("control"), (str, type(None))):
        raise InputError(path, None, "expected the sweep's manifest: an object with 'setup' (a path) and 'control' "
                         "(a path or null)")
    return manifest


class DamagedPart(Exception):
    def __init__(self, path: Path, reason: str):
        self.path, self.reason = path, reason
        super().__init__(f"{path}: {reason}")


def read_part(path: Path, schema: pa.Schema) -> pa.Table:
    """A part, if it has exactly ``schema``'s columns and types, a cell in every row and only
    finite numbers (or none); else :class:`DamagedPart` saying what is wrong."""
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException, ValueError) as exc:
        raise DamagedPart(path, f"not a readable Parquet file ({exc})") from None
    if not table.schema.equals(schema):
        theirs = {f.name: str(f.type) for f in table.schema}
        wrong = [f"{f.name} ({theirs.get(f.name, 'missing')}, expected {f.type})" for f in schema
                 if theirs.get(f.name) != str(f.type)]
        wrong += [f"{n} (not a column of a sweep)" for n in theirs if n not in schema.names]
        raise DamagedPart(path, "columns not as a sweep writes them: " + ", ".join(wrong[:3]))
    if table.column("cell").null_count:
        raise DamagedPart(path, "a row without its cell")
    for field in schema:
        if pa.types.is_floating(field.type) and pc.any(pc.invert(pc.is_finite(table.column(field.name)))).as_py():
            raise DamagedPart(path, f"{field.name}: a number that is not finite")
    return table
