"""The app's views, defined once: the tabs, their number keys, the help and the tests read them here."""

from __future__ import annotations

from typing import NamedTuple


class View(NamedTuple):
    id: str  # the tab's id, the argument of the ``tab`` action
    title: str  # the tab's label
    key: str  # the key that shows it
    help: str  # what it shows, for the help screen


FRAMES = View("frames", "Frames", "1", "frames view: the lip vertices of the current frame")
SYLLABLES = View("syllables", "Syllables", "2", "syllables view: roughness per label, agreement")
COMPARE = View("compare", "Compare", "3", "compare view: every variant run in the session")
FACE = View("face", "Face", "4", "face view: the rendered head")
LANDMARKS = View("landmarks", "Landmarks", "5",
                 "landmarks view: [ ] pick, arrows move, w writes the landmarks= file, m regenerates the mask")

VIEWS: tuple[View, ...] = (FRAMES, SYLLABLES, COMPARE, FACE, LANDMARKS)
