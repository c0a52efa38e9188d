"""A sweep folder's tables (``faceinspect sweep --out DIR``): their columns, reading them, and
their cells as the validity report tests them.

``DIR/sweep.parquet`` holds one row per cell (:data:`SWEEP_SCHEMA`), ``DIR/labels.parquet`` one
per cell and label (:data:`LABEL_SCHEMA`) and ``DIR/frames.parquet`` one per cell and frame
(:data:`FRAME_SCHEMA`); :mod:`faceinspect.reports.sweep_store` writes them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from faceinspect.engine.sweep import ERROR_NAMES
from faceinspect.errors import InputError
from faceinspect.io.perceptual import SCORE_COLUMNS
from faceinspect.metrics.signals import SIGNAL_NAMES
from faceinspect.metrics.truth import MEAN_MINUS_TRUTH, OVER_SMOOTHED, TRUTH_ROUGHNESS
from faceinspect.metrics.validity_report import VALIDITY_SIGNALS, ValidityData, add_errors, validity_report
from faceinspect.reports.validity import column_numbers

TEXT: pa.DataType = pa.string()
NUMBER: pa.DataType = pa.float64()
COUNT: pa.DataType = pa.int32()
FLAG: pa.DataType = pa.bool_()
SWEEP_SCHEMA = pa.schema(
    [("profile", TEXT), ("algorithm", TEXT), ("weights", TEXT), ("radius", TEXT), ("params", TEXT),
     ("discontinuity", TEXT), ("mean_roughness", NUMBER), ("variance", NUMBER)]
    + [(name, NUMBER) for name in ERROR_NAMES]
    + [("control_residual", NUMBER), (TRUTH_ROUGHNESS, NUMBER), (MEAN_MINUS_TRUTH, NUMBER), (OVER_SMOOTHED, FLAG),
       ("frame_rank_lve", NUMBER)] + [(name, NUMBER) for name in SIGNAL_NAMES]
    + [("seconds", NUMBER), ("worker", TEXT), ("cell", TEXT)]
)
LABEL_SCHEMA = pa.schema(
    [("cell", TEXT), ("label_index", COUNT), ("label", TEXT), ("n_frames", COUNT), ("mean_roughness", NUMBER)]
    + [(name, NUMBER) for name in (*ERROR_NAMES, "control_residual", TRUTH_ROUGHNESS, *SIGNAL_NAMES, *SCORE_COLUMNS)]
)
# per cell and frame, the run's per-frame series (``engine.study.frame_series``): float32 keeps
# about 7 significant digits, far finer than frame-to-frame differences, at half the size; the
# cell's key is dictionary-encoded, stored once per part rather than once per frame
SERIES: pa.DataType = pa.float32()
FRAME_SERIES = ("time_s", "roughness", *ERROR_NAMES, "control_residual", TRUTH_ROUGHNESS, *SIGNAL_NAMES)
FRAME_SCHEMA = pa.schema([("cell", pa.dictionary(pa.int32(), pa.string())), ("frame", COUNT)]
                         + [(name, SERIES) for name in FRAME_SERIES])
SWEEP_COLUMNS = tuple(SWEEP_SCHEMA.names)
Series = dict[str, np.ndarray]  # a cell's per-frame series by name
# an error -> its column in the sweep table (the study CSV names them otherwise: reports/validity.py)
SWEEP_ERROR_COLUMNS = {"lve_mm2": "lve_mm2", "lve_mm": "lve_mm", "mve_mm": "mve_mm", "aperture_ratio": "aperture_ratio"}


def frames_table(frames: list[tuple[str, Series]]) -> pa.Table:
    """(cell, series) pairs as one table of ``FRAME_SCHEMA``; a series a cell lacks (no
    teeth, no ground truth) and a NaN frame are null."""
    lengths = [len(next(iter(series.values()), ())) for _, series in frames]
    keys = [key for key, _ in frames]
    columns: dict[str, pa.Array] = {
        "cell": pa.DictionaryArray.from_arrays(pa.array(np.repeat(np.arange(len(keys)), lengths), pa.int32()),
                                               pa.array(keys, TEXT)),
        "frame": pa.array(np.concatenate([np.arange(n, dtype=np.int32) for n in lengths] or [np.zeros(0, np.int32)])),
    }
    for name in FRAME_SERIES:
        values = np.concatenate([np.asarray(series[name], np.float32) if name in series else np.full(n, np.nan, np.float32)
                                 for (_, series), n in zip(frames, lengths, strict=True)] or [np.zeros(0, np.float32)])
        columns[name] = pa.array(values, SERIES, mask=np.isnan(values))
    return pa.Table.from_pydict(columns, schema=FRAME_SCHEMA)


def series_by_cell(table: pa.Table) -> dict[str, Series]:
    """The inverse of ``frames_table``: each cell's series in frame order, without the series
    that are null at every frame (what the cell did not measure)."""
    if not table.num_rows:
        return {}
    cells = table.unify_dictionaries().column("cell").combine_chunks()
    encoded = cells if isinstance(cells, pa.DictionaryArray) else pc.dictionary_encode(cells)
    assert isinstance(encoded, pa.DictionaryArray)
    keys, codes = encoded.dictionary.to_pylist(), encoded.indices.to_numpy()
    frame = table.column("frame").to_numpy()
    order = np.lexsort((frame, codes))
    starts = np.flatnonzero(np.r_[True, np.diff(codes[order]) != 0])
    columns = {name: table.column(name).to_numpy(zero_copy_only=False)[order] for name in FRAME_SERIES
               if name in table.column_names}
    out: dict[str, Series] = {}
    for first, end in zip(starts, [*starts[1:], len(order)], strict=True):
        series = {name: values[first:end] for name, values in columns.items()}
        out[keys[codes[order[first]]]] = {name: v for name, v in series.items() if not np.isnan(v).all()}
    return out


def read_sweep_table(folder: Path | str) -> list[dict[str, Any]]:
    """The rows of ``DIR/sweep.parquet`` (a folder or the file itself)."""
    path = Path(folder)
    if path.is_dir():
        path = path / "sweep.parquet"
    if not path.is_file():
        raise InputError(path, None, "sweep table not found (run 'faceinspect sweep --out DIR' first)")
    try:
        return pq.read_table(path).to_pylist()
    except (OSError, pa.ArrowInvalid) as exc:
        raise InputError(path, None, f"expected a sweep table written by faceinspect ({exc})") from None


def read_sweep_labels(folder: Path | str) -> list[dict[str, Any]]:
    """The rows of ``DIR/labels.parquet``: one per cell and label."""
    path = Path(folder) / "labels.parquet"
    if not path.is_file():
        raise InputError(path, None, "sweep labels not found (run 'faceinspect sweep --out DIR' first)")
    try:
        return pq.read_table(path).to_pylist()
    except (OSError, pa.ArrowInvalid) as exc:
        raise InputError(path, None, f"expected a sweep's labels written by faceinspect ({exc})") from None


def read_sweep_data(folder: Path | str) -> ValidityData:
    """A sweep folder's cells, labels and per-frame series, as ``faceinspect validity --sweep DIR`` tests them."""
    return data_from_sweep_rows(read_sweep_table(folder), read_sweep_labels(folder), str(folder),
                                read_sweep_frames(folder))


def read_sweep_frames(folder: Path | str) -> dict[str, Series]:
    """Each cell's per-frame series from ``DIR/frames.parquet``; nothing for a sweep written
    before sweeps kept them (its validity report then has no frames level)."""
    path = Path(folder) / "frames.parquet"
    if not path.is_file():
        return {}
    try:
        return series_by_cell(pq.read_table(path))
    except (OSError, pa.ArrowInvalid, KeyError) as exc:
        raise InputError(path, None, f"expected a sweep's frames written by faceinspect ({exc})") from None


def data_from_sweep_rows(rows: list[dict[str, Any]], labels: list[dict[str, Any]], source: str,
                         frames: dict[str, dict[str, np.ndarray]] | None = None) -> ValidityData:
    """The cells of a sweep table, with their label rows (``labels.parquet``) and per-frame
    series (``frames.parquet``) where given. A null in a label row is a value the label does
    not have (no perceptual score, no ground truth), left out as the study's tables leave it."""
    path = Path(source)
    names = [r["cell"] for r in rows]
    values = {s: column_numbers(rows, column, path) for s, column in VALIDITY_SIGNALS.items()}
    raw = {e: column_numbers(rows, c, path) for e, c in SWEEP_ERROR_COLUMNS.items()}
    families = [f"{r['profile']}/{r['algorithm']}" if len({x['profile'] for x in rows}) > 1 else r["algorithm"]
                for r in rows]
    data = ValidityData(source, names, families, add_errors(values, raw))
    # the family is the plot's colour: what tells a family's cells apart is their weights and radius
    data.titles = [" ".join(v for v in (r["weights"], r["radius"]) if v and v != "none") or r["algorithm"] for r in rows]
    for entry in labels:
        data.labels.setdefault(entry["cell"], []).append(
            {k: float(v) for k, v in entry.items()
             if k not in ("cell", "label", "label_index") and v is not None and not isinstance(v, str)})
    data.frames = {name: frames[name] for name in names if frames and frames.get(name)}
    return data


def sweep_validity_report(rows: list[dict[str, Any]], labels: list[dict[str, Any]] | None = None,
                          source: str = "sweep", frames: dict[str, Series] | None = None) -> dict[str, Any]:
    """``faceinspect validity``'s report over the cells (docs/metrics.md#validity): every signal
    against every error, pooled and within algorithm families, with permutation p-values, and
    over frames and labels; with several profiles the variants level per profile too (heads and
    control meshes differ in scale)."""
    report = validity_report(data_from_sweep_rows(rows, labels or [], source, frames))
    report["profiles"] = {}
    profiles = list(dict.fromkeys(r["profile"] for r in rows))
    if len(profiles) > 1:
        for profile in profiles:
            mine = [r for r in rows if r["profile"] == profile]
            report["profiles"][profile] = validity_report(data_from_sweep_rows(mine, [], source))["signals"]
    return report
