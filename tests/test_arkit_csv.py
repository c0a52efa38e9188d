"""ARKit blendshape CSVs (faceinspect/io/arkit_csv.py): MediaPipe's, with a frame column."""

from __future__ import annotations

import numpy as np
from helpers import HEAD_NAMES


def test_mediapipe_blendshape_csv_with_a_frame_column():
    from faceinspect.io.arkit_csv import parse_arkit_csv

    text = "frame,_neutral,jawOpen,mouthSmileLeft\n0,0.9,0.1,0\n1,0.8,0.2,0.05\n3,0.7,0.3,0.1\n"
    anim = parse_arkit_csv(text, "mp.csv", HEAD_NAMES, fps=30)
    np.testing.assert_allclose(anim.times, [0, 1 / 30, 3 / 30])
    assert anim.weights is not None
    assert anim.weights[2, HEAD_NAMES.index("jawOpen")] == 0.3
    assert sum("no column for 50 ARKit" in w for w in anim.warnings) == 1
