"""Where ``faceinspect study --csv FILE`` writes its per-frame and per-label tables: a module
of its own so that the study's CLI, which checks these paths before it runs, imports nothing of
the validity statistics (scipy.stats alone took 0.3-0.5 s of every cold study)."""

from __future__ import annotations

from pathlib import Path


def study_sidecars(csv_path: Path | str) -> tuple[Path, Path]:
    """The per-frame and per-label tables ``faceinspect study --csv FILE`` writes beside FILE."""
    path = Path(csv_path)
    return path.with_name(path.stem + ".frames.csv"), path.with_name(path.stem + ".labels.csv")
