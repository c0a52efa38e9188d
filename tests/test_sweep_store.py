"""A sweep folder's store (faceinspect/reports/sweep_store.py): a sweep runs only into a new, empty
or sweep folder."""

from __future__ import annotations

from faceinspect.cli.main import main


def test_sweep_refuses_a_folder_that_is_not_a_sweep(tmp_path, capsys):
    folder = tmp_path / "papers"
    folder.mkdir()
    (folder / "draft.tex").write_text("mine\n")
    assert main(["sweep", "--algorithms", "barycentrics2", "--workers", "1", "--out", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "expected a new or empty folder for the sweep" in err and "draft.tex" in err
    assert sorted(p.name for p in folder.iterdir()) == ["draft.tex"]
    file = tmp_path / "file"
    file.write_text("x")
    assert main(["sweep", "--algorithms", "barycentrics2", "--workers", "1", "--out", str(file)]) == 2
    assert "expected a folder for the sweep, found a file" in capsys.readouterr().err
