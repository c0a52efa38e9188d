"""The ``faceinspect`` entry point (faceinspect/cli/main.py): an error is one line, with no raw
numpy warning before it."""

from __future__ import annotations

import subprocess
import sys

from helpers import CHILD_ENV

NOISY_COMMAND = """
import sys
import numpy as np
import faceinspect.cli.algorithms as command
import faceinspect.cli.main as cli
from faceinspect.errors import InputError

def noisy(args):
    np.log(np.zeros(3))  # divide by zero: a RuntimeWarning
    np.float64(1e308) * 10  # overflow
    raise InputError(None, None, "the one line")

command.run = noisy
sys.exit(cli.main(["algorithms"]))
"""


def test_no_raw_runtime_warning_is_printed(tmp_path):
    proc = subprocess.run([sys.executable, "-c", NOISY_COMMAND], capture_output=True, text=True, cwd=tmp_path, env=CHILD_ENV)
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == ["faceinspect: error: the one line"], proc.stderr
