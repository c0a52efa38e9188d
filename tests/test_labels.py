"""Labels (faceinspect/io/labels.py): Audacity label tracks round trip, and their errors."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import audacity_track

from faceinspect.errors import InputError
from faceinspect.io.labels import Label, frame_ranges, parse_labels


def test_audacity_labels_round_trip_and_errors():
    labels = parse_labels("0.000000\t0.480000\tpa\n0.48\t0.96\tpi\n")
    assert labels == [Label(0, 0.48, "pa"), Label(0.48, 0.96, "pi")]
    assert parse_labels(audacity_track(labels)) == labels
    with pytest.raises(InputError) as info:
        parse_labels("0\t1\tpa\n2\t1\tpi\n", "l.txt")
    assert info.value.line == 2
    with pytest.raises(InputError):
        parse_labels("0\tpa\n", "l.txt")
    assert frame_ranges(labels, np.arange(25) * 0.04).tolist() == [[0, 12], [12, 24]]
