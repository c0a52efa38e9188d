import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _candide_path() -> Path | None:
    """The real CANDIDE-3 lives outside the repository (it is not ours to commit)."""
    candidates = []
    if os.environ.get("FACEINSPECT_CANDIDE"):
        candidates.append(Path(os.environ["FACEINSPECT_CANDIDE"]))
    for parent in [REPO, *REPO.parents]:
        candidates.append(parent.parent / "shared" / "data" / "candide3" / "candide3.wfm")
        candidates.append(parent / "shared" / "data" / "candide3" / "candide3.wfm")
    candidates.append(Path("/work/shared/data/candide3/candide3.wfm"))
    return next((c for c in candidates if c.is_file()), None)


CANDIDE = _candide_path()


@pytest.fixture(scope="session")
def candide_path() -> Path:
    if CANDIDE is None:
        if os.environ.get("CI"):
            pytest.fail("CANDIDE-3 not found (set FACEINSPECT_CANDIDE); CI must test with it")
        pytest.skip("CANDIDE-3 wireframe not available here")
    return CANDIDE


@pytest.fixture(scope="session", autouse=True)
def prepared_processes():
    """The fork server started while stderr is a real descriptor, as the inspector does: once a
    test has loaded bpy, this process no longer forks its pools (engine.processes), and a later
    test that starts one under capsys would otherwise find no descriptor to hand over."""
    from faceinspect.engine.processes import prepare_processes

    prepare_processes()


@pytest.fixture(scope="session")
def blender_extra():
    """Skips a test that needs bpy where the ``blender`` extra is not installed; CI, on the Python
    its wheels exist for, must have it."""
    import sys

    from faceinspect.io.blender import blender_installed

    if not blender_installed():
        if os.environ.get("CI") and sys.version_info[:2] == (3, 11):
            pytest.fail("bpy not installed: CI must install the blender extra (pip install '.[blender]')")
        pytest.skip("needs the blender extra (bpy 5.0.1, CPython 3.11 only): pip install '.[blender]'")


@pytest.fixture(scope="session")
def default_scene():
    from faceinspect.engine.loading import load_scene

    return load_scene()


@pytest.fixture(scope="session")
def default_engine(default_scene):
    from faceinspect.engine.run import Engine

    return Engine(default_scene)


@pytest.fixture(scope="session")
def default_result(default_engine):
    from faceinspect.engine.variant import Variant

    return default_engine.run(Variant.create())


@pytest.fixture()
def default_app(default_scene, default_engine, default_result):
    """The TUI on the default profile, its scene loaded once for all tests and its default variant
    already run (the app shows it from the cache)."""
    from tui_helpers import shared_session

    from faceinspect.tui.app import FaceInspectApp

    session = shared_session(default_scene, default_engine)
    session.add(default_result)
    return FaceInspectApp(session=session)


@pytest.fixture()
def fresh_default_app(default_scene, default_engine):
    """The TUI on the default scene loaded once, running its variant itself (as a user sees it)."""
    from tui_helpers import shared_session

    from faceinspect.tui.app import FaceInspectApp

    return FaceInspectApp(session=shared_session(default_scene, default_engine))


@pytest.fixture(scope="session")
def candide_scene(candide_path):
    from faceinspect.engine.loading import load_scene

    return load_scene(control_override=candide_path)
