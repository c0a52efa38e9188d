"""Reports and exports of run results (thesis formats, CSV)."""
