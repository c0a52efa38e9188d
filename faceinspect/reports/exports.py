"""``dataMetrics.txt``, ``resultados.txt``, ``syllables.csv`` and ``segments.csv`` (thesis §3.2.2),
and ``variant.json``, which records the run they come from (the thesis' formats have no room
for it: see docs/formats.md).

``resultados.txt`` and ``syllables.csv`` have one row per label (a label said several times is
one row over all its segments), in order of first appearance; ``segments.csv`` one row per
segment, in the label file's order. Text is UTF-8. ``resultados.txt`` is read as
whitespace-separated fields, as the thesis' program read it, so a label's spaces are written as
``_`` there (``whole_take``); the CSVs keep the label as it is.

Numbers are printed as C++ streams print them by default (6 significant digits, ``%g``), so
files are comparable with the thesis' own. The files are written atomically as
a set, into a folder that holds no earlier export unless overwriting is asked for (else
``DIR-2``, ``DIR-3``...).
"""

from __future__ import annotations

import csv
import io
import json
import re
from pathlib import Path

import numpy as np

from faceinspect.engine.run import RunResult
from faceinspect.errors import FaceinspectError
from faceinspect.io.folders import plan_folder, write_folder_set
from faceinspect.io.perceptual import PerceptualTable
from faceinspect.metrics.agreement import DIFFICULT_BELOW_PCT

EXPORT_FILES = ("dataMetrics.txt", "resultados.txt", "syllables.csv", "segments.csv", "variant.json")
WHITESPACE = re.compile(r"\s+")


CPP_STREAM = "%g"  # how a C++ ``operator<<`` prints a double by default: 6 significant digits


def cpp_stream_number(x: float) -> str:
    """``x`` as a C++ ``operator<<`` prints a double by default (``CPP_STREAM``)."""
    return CPP_STREAM % float(x)


def format_data_metrics(result: RunResult) -> str:
    lines = []
    for f in range(result.n_frames):
        t = cpp_stream_number(result.times[f])
        for label, (lo, hi, mean) in zip(result.lip_labels, result.per_lip[f], strict=True):
            lines.append(f"{f} {t} {int(label)} {cpp_stream_number(lo)} {cpp_stream_number(hi)} {cpp_stream_number(mean)}")
        lo, hi, mean = result.summary[f]
        lines.append(f"{f} {t} -1 {cpp_stream_number(lo)} {cpp_stream_number(hi)} {cpp_stream_number(mean)}")
    return "\n".join(lines) + "\n"


def resultados_label(label: str) -> str:
    """A label as one whitespace-free field of ``resultados.txt`` (spaces and tabs become ``_``)."""
    return WHITESPACE.sub("_", label.strip()) or "_"


def format_resultados(result: RunResult) -> str:
    table = result.syllables
    return "".join(
        f"{resultados_label(s)} {cpp_stream_number(m)} {int(n)}\n"
        for s, m, n in zip(table.syllables, table.mean_roughness, table.n_frames, strict=True)
    )


def format_variant_record(result: RunResult) -> str:
    """``variant.json``: which profile and variant the other files of the export measure."""
    from faceinspect import __version__

    record = {"profile": result.scene_name, **result.variant.description(),
              "file_name": result.variant.file_name(result.scene_name), "n_frames": int(result.n_frames),
              "faceinspect": __version__}
    return json.dumps(record, indent=2, ensure_ascii=False) + "\n"


def syllable_rows(result: RunResult, perceptual: PerceptualTable | None, report: dict | None = None) -> list[dict]:
    """One row per syllable; ``report`` is the run's agreement report (predicted flags)."""
    table = result.syllables
    predicted = None if report is None else set(report["predicted_difficult"])
    rows = []
    for i, syllable in enumerate(table.syllables):
        row = {"syllable": syllable, "n_frames": int(table.n_frames[i]), "mean_roughness": float(table.mean_roughness[i])}
        if len(table.n_segments):
            row["n_segments"] = int(table.n_segments[i])
        for name, values in table.extra.items():
            row[name] = float(values[i])
        if perceptual is not None and syllable in perceptual.syllables:
            anim, real = perceptual.lookup(syllable)
            row.update(perceptual.scores(syllable))
            row.update(difficult_animation=int(anim < DIFFICULT_BELOW_PCT), difficult_real_video=int(real < DIFFICULT_BELOW_PCT))
        if predicted is not None:
            row["predicted_difficult"] = int(syllable in predicted)
        rows.append(row)
    return rows


def segment_rows(result: RunResult) -> list[dict]:
    """One row per segment: ``label,start_s,end_s,n_frames,mean_roughness`` and the per-frame
    ground-truth errors averaged over the segment's frames."""
    segments = result.syllables.segments
    if segments is None:
        return []
    rows = []
    for i, label in enumerate(segments.labels):
        row = {"label": label, "start_s": float(segments.starts[i]), "end_s": float(segments.ends[i]),
               "n_frames": int(segments.n_frames[i]), "mean_roughness": float(segments.mean_roughness[i])}
        for name, values in segments.extra.items():
            row[name] = float(values[i])
        rows.append(row)
    return rows


def _csv_value(value: object) -> object:
    """Floats as C++ streams print them, yes/no flags as 1 and 0."""
    if isinstance(value, float):  # numpy's float64 too
        return cpp_stream_number(value)
    return int(value) if isinstance(value, bool) else value


def format_csv(rows: list[dict]) -> str:
    """``rows`` as CSV: the columns in the order they first appear, a missing cell empty."""
    if not rows:
        return ""
    columns = list(dict.fromkeys(column for row in rows for column in row))
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    # a plain writer over lists: csv.DictWriter checks every row's keys, a third of the time
    writer.writerows([_csv_value(row.get(column, "")) for column in columns] for row in rows)
    return out.getvalue()


def export_folder(path: Path, overwrite: bool = False) -> Path:
    """Check, before any work, that an export can go to ``path`` (a new or empty folder, one
    holding an earlier export, or with ``overwrite`` only an earlier export); the absolute path.
    Where the set lands (``path`` or the first free ``path-N``) is decided atomically when it is
    written."""
    return plan_folder(path, EXPORT_FILES, overwrite)


class NonFiniteResult(FaceinspectError):
    """A run produced NaN or infinity: nothing is exported (bad input slipped past a reader)."""


def check_finite_export(result: RunResult, rows: list[dict]) -> None:
    """Refuse to export a NaN or an infinity: every number of the four files is finite."""
    arrays = {"time": result.times, "per-lip roughness": result.per_lip, "summary roughness": result.summary,
              "syllable mean roughness": result.syllables.mean_roughness}
    for name, values in arrays.items():
        values = np.asarray(values, float)
        if not np.all(np.isfinite(values)):
            frame = int(np.flatnonzero(~np.isfinite(values).reshape(len(values), -1).all(axis=1))[0]) if values.ndim else 0
            raise NonFiniteResult(f"refusing to export {result.variant.label}: {name} is not finite (entry {frame}); "
                                  "check the animation and the algorithm parameters")
    for row in rows:
        for column, value in row.items():
            if isinstance(value, float) and not np.isfinite(value):
                raise NonFiniteResult(
                    f"refusing to export {result.variant.label}: {column} of syllable "
                    f"{row.get('syllable', row.get('label'))!r} is {value}; check the animation and the algorithm parameters"
                )


def export_run(result: RunResult, folder: Path, perceptual: PerceptualTable | None = None,
               report: dict | None = None, overwrite: bool = False) -> Path:
    """Write the export's files as one set (see ``faceinspect.io.folders``); the folder used."""
    rows = syllable_rows(result, perceptual, report)
    segments = segment_rows(result)
    check_finite_export(result, rows + segments)
    texts = (format_data_metrics(result), format_resultados(result), format_csv(rows), format_csv(segments),
             format_variant_record(result))
    files = dict(zip(EXPORT_FILES, texts, strict=True))
    return write_folder_set(folder, files, overwrite)
