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


@pytest.fixture(scope="session")
def default_scene():
    from faceinspect.engine.scene import load_scene

    return load_scene()


@pytest.fixture(scope="session")
def default_engine(default_scene):
    from faceinspect.engine.run import Engine

    return Engine(default_scene)


@pytest.fixture(scope="session")
def default_result(default_engine):
    from faceinspect.engine.variant import Variant

    return default_engine.run(Variant.create())


@pytest.fixture(scope="session")
def candide_scene(candide_path):
    from faceinspect.engine.scene import load_scene

    return load_scene(control_override=candide_path)
