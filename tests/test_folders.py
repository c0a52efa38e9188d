"""Folders written as one set (faceinspect/io/folders.py): a writer killed at any moment leaves
only whole sets."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time

from helpers import CHILD_ENV

from faceinspect.reports.exports import EXPORT_FILES

EXPORT_LOOP = """
import sys
from faceinspect.io.folders import write_folder_set
from faceinspect.reports.exports import EXPORT_FILES
files = {name: ("x" * 199 + "\\n") * 20000 for name in EXPORT_FILES}
print("ready", flush=True)
while True:
    write_folder_set(sys.argv[1], files)
"""


def test_a_writer_killed_at_random_moments_leaves_only_whole_sets(tmp_path):
    """A process writing 4 MB sets in a loop, SIGKILLed at random: every folder it left is
    complete, and the next write removes its temporaries."""
    rng = random.Random(14)
    for _ in range(12):
        proc = subprocess.Popen([sys.executable, "-c", EXPORT_LOOP, str(tmp_path / "set")], stdout=subprocess.PIPE, env=CHILD_ENV)
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == b"ready"
        time.sleep(rng.uniform(0.0, 0.4))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        for folder in (p for p in tmp_path.iterdir() if not p.name.startswith(".")):
            assert sorted(q.name for q in folder.iterdir()) == sorted(EXPORT_FILES)
            assert all((folder / n).stat().st_size == 4_000_000 for n in EXPORT_FILES)
    from faceinspect.io.folders import write_folder_set

    write_folder_set(tmp_path / "set", {n: "x\n" for n in EXPORT_FILES})
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
