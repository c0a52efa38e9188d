"""Where a variant switch spends its time: bind + run of study variants with the scene loaded
and what variants share already computed (as ``faceinspect bench``'s ``switch_seconds``),
split into the run's own stages (``RunResult.seconds``: bind, deform and measure summed over
the run's threads, then the panel signals). A developer's profile, not part of the install:

    python scripts/switch_breakdown.py [LETTERS]     # default: every study variant but Blender's

One JSON object per line, per variant; docs/performance.md shows its figures.
"""

from __future__ import annotations

import json
import sys
import time

from faceinspect.bench.peers import own_study
from faceinspect.engine.loading import load_scene
from faceinspect.engine.processes import interactive_threads
from faceinspect.engine.run import Engine


def main(letters: str | None = None) -> None:
    engine = Engine(load_scene(), threads=interactive_threads()).prepare_shared()
    for study in own_study():
        if letters and study.letter not in letters:
            continue
        start = time.perf_counter()
        result = engine.run(study.variant)
        wall = time.perf_counter() - start
        print(json.dumps({"letter": study.letter, "wall_s": round(wall, 3),
                          **{k: round(v, 3) for k, v in result.seconds.items()}}), flush=True)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
