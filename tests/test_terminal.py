"""The inspector as a user runs it: in tmux (a real pseudo-terminal, where Textual replaces
stderr and draws on a real tty), read back with capture-pane."""

import re
import time
from pathlib import Path

import pytest
from terminal import Tmux, alive, children, descendants

from faceinspect.engine.study import read_study
from faceinspect.tui.views import VIEWS

pytestmark = pytest.mark.tui


@pytest.fixture
def tmux(tmp_path, request):
    size = getattr(request, "param", (120, 45))
    term = Tmux(tmp_path, size)
    yield term
    term.close()


def compare_letters(screen: str) -> set[str]:
    """Letters in the '#' column of the Compare table (rows look like '│  ★  B  barycentrics2 …')."""
    return set(re.findall(r"│\s+★?\s+([A-Z])\s{2}\S", screen))


def test_the_study_runs_from_a_real_terminal(tmux):
    tmux.wait_for(lambda s: "mean 0." in s)  # the default variant has run
    tmux.press("S")
    letters = {s.letter for s in read_study()}  # the thesis' A-R and the two beyond it
    screen = tmux.wait_for(lambda s: f"study: {len(letters)} variants" in s or "failed" in s, timeout=180)
    assert "failed" not in screen, screen
    assert compare_letters(screen) == letters, screen


def test_the_arrow_keys_move_the_frames_table_right_after_start(tmux):
    tmux.wait_for(lambda s: "mean 0." in s and "lip vertex 0:" in s)  # the sparkline of the highlighted row
    tmux.press("Down", "Down")  # no Tab, no click first: the view's table has the keys
    tmux.wait_for(lambda s: "lip vertex 2:" in s, timeout=30)
    tmux.press("2", "Right")  # Syllables: its table has them, and → scrolls it rather than stepping frames
    tmux.press("1")
    screen = tmux.wait_for(lambda s: "frame 0/" in s and "lip vertex 2:" in s, timeout=30)
    assert "frame 0/491" in screen


def image_rows(ansi: str) -> list[str]:
    """Lines of the pane that hold the Face view's half-block picture."""
    return [line for line in ansi.splitlines() if line.count("▀") > 10]


@pytest.mark.parametrize("tmux", [(80, 24)], indirect=True)
def test_face_view_in_tmux_at_80x24(tmux):
    tmux.wait_for(lambda s: "mean 0." in s)
    tmux.press("4")
    screen = tmux.wait_for(lambda s: "ground truth" in s and s.count("▀") > 200 and "rendering" not in s)
    assert "frame 0 " in screen
    frame0 = image_rows(tmux.screen_ansi())
    assert len(frame0) >= 8
    for key in ("right",) * 16:
        tmux.press(key)
    tmux.wait_for(lambda s: "frame 16 " in s and "rendering" not in s)
    time.sleep(0.5)
    frame16 = image_rows(tmux.screen_ansi())
    assert frame16 != frame0  # the mouth has opened for "pa"
    tmux.press("h")
    tmux.wait_for(lambda s: "heat map on" in s and "heat 0–" in s and "rendering" not in s)
    time.sleep(0.5)
    heat = image_rows(tmux.screen_ansi())
    assert heat != frame16
    tmux.press("h", "c")
    tmux.wait_for(lambda s: "control mesh on" in s and "heat map off" in s and "rendering" not in s)
    time.sleep(0.5)
    overlay = image_rows(tmux.screen_ansi())
    assert overlay != frame16 and overlay != heat
    tmux.press("e")
    dialog = tmux.wait_for(lambda s: "this folder:" in s)
    assert "segments.csv of the" in dialog  # the dialog text is whole at 80 columns


def face_frame(screen: str, playing: bool = False) -> int | None:
    """The frame the Face view's numbers are at ('frame 42  barycentrics2 …'; 'frame 42 ▶  …'
    while playing), if it is ``playing`` or not as asked."""
    found = re.search(r"\bframe (\d+)( ▶)?  ", screen)
    return None if found is None or bool(found.group(2)) != playing else int(found.group(1))


@pytest.mark.parametrize("tmux", [(80, 24)], indirect=True)
def test_after_a_pause_the_face_view_shows_the_frame_it_paused_on(tmux):
    tmux.wait_for(lambda s: "mean 0." in s)
    tmux.press("4")
    tmux.wait_for(lambda s: "ground truth" in s and s.count("▀") > 200 and "rendering" not in s)
    tmux.press("space")
    tmux.wait_for(lambda s: (face_frame(s, playing=True) or 0) >= 40)  # played a while, rendering ahead
    tmux.press("space")
    paused = face_frame(tmux.wait_for(lambda s: face_frame(s) is not None, timeout=30))
    assert paused is not None
    # the numbers stop at once; the pictures of that frame follow, whether they were queued
    # ahead while playing or not
    tmux.wait_for(lambda s: "rendering" not in s and face_frame(s) == paused, timeout=60)
    time.sleep(0.5)  # the pictures were set with their captions: let the terminal draw them
    after_pause = image_rows(tmux.screen_ansi())
    assert face_frame(tmux.screen()) == paused
    tmux.press("right")
    tmux.wait_for(lambda s: face_frame(s) == paused + 1 and "rendering" not in s)
    tmux.press("left")  # back: the frame's pictures from the cache
    tmux.wait_for(lambda s: face_frame(s) == paused and "rendering" not in s)
    time.sleep(0.5)
    assert image_rows(tmux.screen_ansi()) == after_pause


def fork_server_workers(app: int) -> tuple[int, list[int]] | None:
    """The inspector's fork server and the study workers it forked, once there are two."""
    for pid in children(app):
        try:
            command = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if b"forkserver" in command:
            workers = [child for child in children(pid) if alive(child)]
            return (pid, workers) if len(workers) >= 2 else None
    return None


def study_workers(app: int, timeout: float = 120) -> tuple[int, list[int]]:
    """The inspector's fork server and its study workers, once both workers are up."""
    deadline = time.monotonic() + timeout
    while (found := fork_server_workers(app)) is None:
        assert time.monotonic() < deadline, "the study's workers did not start"
        time.sleep(0.05)
    return found


def test_sigterm_during_the_study_ends_the_app_and_every_process_it_started(tmux):
    import os
    import signal

    tmux.wait_for(lambda s: "mean 0." in s)
    app = tmux.app_pid()
    tmux.press("S")
    study_workers(app)
    family = [app, *descendants(app)]
    os.kill(app, signal.SIGTERM)
    screen = tmux.wait_for(lambda s: "EXITED" in s, timeout=30)
    assert "EXITED 0" in screen  # a clean exit, the terminal given back
    deadline = time.monotonic() + 20
    while any(alive(p) for p in family) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [p for p in family if alive(p)]


def test_a_killed_inspectors_study_workers_and_fork_server_die_within_2_s(tmux):
    """SIGKILL leaves the inspector no clean-up: its fork server must die with it (the
    kernel's parent-death signal, armed as the fork server starts), and the study's workers
    with the fork server. Without that the fork server waited for the workers, which hold its
    pipe, and they went on running variants nobody would collect."""
    import os
    import signal

    tmux.wait_for(lambda s: "mean 0." in s)
    app = tmux.app_pid()
    tmux.press("S")
    fork_server, workers = study_workers(app)
    family = [app, *descendants(app)]
    try:
        os.kill(app, signal.SIGKILL)
        killed = time.monotonic()
        while [p for p in family if alive(p)] and time.monotonic() - killed < 2.0:
            time.sleep(0.02)
        assert not [p for p in family if alive(p)], (
            f"alive 2 s after the inspector's SIGKILL: {[p for p in family if alive(p)]} "
            f"(fork server {fork_server}, workers {workers})")
    finally:
        for pid in family:  # orphans, should the test fail
            if alive(pid):
                os.kill(pid, signal.SIGKILL)

@pytest.mark.slow
def test_the_bench_times_keystrokes_on_the_inspector_in_a_pseudo_terminal():
    from faceinspect.bench.keystrokes import keystroke_ms

    report = keystroke_ms(steps=3)
    for view in ("frames", "face"):
        median, worst = report[f"{view}_step_ms"], report[f"{view}_step_max_ms"]
        assert 0 < median <= worst < 30_000  # each step's new frame number reached the terminal
    # every view's own content reached the terminal, on its first visit and again
    assert set(report["view_first_ms"]) == {view.id for view in VIEWS[1:]}
    assert set(report["view_again_ms"]) == {view.id for view in VIEWS}
    assert all(0 < ms < 30_000 for visits in ("view_first_ms", "view_again_ms") for ms in report[visits].values())
