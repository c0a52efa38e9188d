"""``dataMetrics.txt``, ``resultados.txt`` and ``syllables.csv`` (SPEC §6, thesis §3.2.2).

Numbers are printed as C++ streams print them by default (6 significant digits, ``%g``), so
files are comparable with the thesis' own. Files are written atomically, into a folder that
holds no earlier export unless overwriting is asked for (else ``DIR-2``, ``DIR-3``...).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path


from faceinspect.engine.run import RunResult
from faceinspect.io.atomic import write_text_atomic
from faceinspect.io.perceptual import PerceptualTable
from faceinspect.metrics.agreement import DIFFICULT_BELOW_PCT

EXPORT_FILES = ("dataMetrics.txt", "resultados.txt", "syllables.csv")


def g(x: float) -> str:
    """C++ ``operator<<`` default formatting of a double."""
    return f"{float(x):g}"


def format_data_metrics(result: RunResult) -> str:
    lines = []
    for f in range(result.n_frames):
        t = g(result.times[f])
        for label, (lo, hi, mean) in zip(result.lip_labels, result.per_lip[f]):
            lines.append(f"{f} {t} {int(label)} {g(lo)} {g(hi)} {g(mean)}")
        lo, hi, mean = result.summary[f]
        lines.append(f"{f} {t} -1 {g(lo)} {g(hi)} {g(mean)}")
    return "\n".join(lines) + "\n"


def format_resultados(result: RunResult) -> str:
    table = result.syllables
    return "".join(f"{s} {g(m)} {int(n)}\n" for s, m, n in zip(table.syllables, table.mean_roughness, table.n_frames))


def syllable_rows(result: RunResult, perceptual: PerceptualTable | None, report: dict | None = None) -> list[dict]:
    """One row per syllable; ``report`` is the run's agreement report (predicted flags)."""
    table = result.syllables
    predicted = None if report is None else set(report["predicted_difficult"])
    rows = []
    for i, syllable in enumerate(table.syllables):
        row = {"syllable": syllable, "n_frames": int(table.n_frames[i]), "mean_roughness": float(table.mean_roughness[i])}
        for name, values in table.extra.items():
            row[name] = float(values[i])
        if perceptual is not None and syllable in perceptual.syllables:
            anim, real = perceptual.lookup(syllable)
            row.update(animation_recognition_pct=anim, real_video_recognition_pct=real,
                       difficult_animation=int(anim < DIFFICULT_BELOW_PCT), difficult_real_video=int(real < DIFFICULT_BELOW_PCT))
        if predicted is not None:
            row["predicted_difficult"] = int(syllable in predicted)
        rows.append(row)
    return rows


def format_csv(rows: list[dict]) -> str:
    if not rows:
        return ""
    columns = list(rows[0])
    for row in rows[1:]:
        columns += [c for c in row if c not in columns]
    out = io.StringIO()
    writer = csv.DictWriter(out, columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (g(v) if isinstance(v, float) else v) for k, v in row.items()})
    return out.getvalue()


def export_folder(path: Path, overwrite: bool = False) -> Path:
    """``path`` unless it already holds an export and ``overwrite`` is off; then the first free
    ``path-N``."""
    path = Path(path)
    if overwrite or not any((path / f).exists() for f in EXPORT_FILES):
        return path
    n = 2
    while any((path.with_name(f"{path.name}-{n}") / f).exists() for f in EXPORT_FILES):
        n += 1
    return path.with_name(f"{path.name}-{n}")


def export_run(result: RunResult, folder: Path, perceptual: PerceptualTable | None = None,
               report: dict | None = None, overwrite: bool = False) -> Path:
    folder = export_folder(folder, overwrite)
    write_text_atomic(folder / "dataMetrics.txt", format_data_metrics(result))
    write_text_atomic(folder / "resultados.txt", format_resultados(result))
    write_text_atomic(folder / "syllables.csv", format_csv(syllable_rows(result, perceptual, report)))
    return folder
