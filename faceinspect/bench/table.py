"""The bench's figures as one table (``faceinspect bench`` prints it): each target with its
verdict, then the stages, Blender's deformers, the scaling, the inspector and the sweep."""

from __future__ import annotations

from typing import Any

from rich.table import Table
from rich.text import Text


def blender_rows(peers: dict[str, Any]) -> list[tuple[str, str, Text]]:
    """The bench table's rows for Blender's deformers beside ours (``bench.peers``); Text, as
    the install hint's [blender] is no markup."""
    if "skipped" in peers:
        return [("Blender's Surface Deform per frame", "skipped", Text(peers["skipped"]))]
    linear, planar = peers["fastest_linear"], peers["planarbones"]
    return [
        ("Blender's Surface Deform per frame", f"{peers['surfacedeform_ms']:.3f} ms",
         Text(f"{peers['surfacedeform_vs_linear']:.0f}x our fastest linear ({linear['letter']} {linear['variant']}, "
              f"{linear['ms']:.3f} ms), {peers['surfacedeform_vs_planarbones']:.1f}x Planar Bones ({planar['letter']}, "
              f"{planar['ms']:.3f} ms); whole head, {peers['frames']} frames")),
        ("Blender's Laplacian Deform per frame", f"{peers['laplacian_ms']:.3f} ms",
         Text(f"{peers['laplacian_vs_linear']:.0f}x our fastest linear")),
    ]


def bench_table(report: dict[str, Any]) -> Table:
    """``report``: run_bench's figures, the inspector's and ``targets`` (check_targets)."""
    table = Table(title="faceinspect bench", show_header=True)
    for c in ("figure", "value", "baseline / note"):
        table.add_column(c)
    for target in report["targets"]:
        verdict = "met" if target["met"] else "[bold red]NOT met[/bold red]"
        table.add_row(target["what"], f"{target['value']:.3g} {target['unit']}", f"target {target['target']}: {verdict}")
    slowest = max(report["switch_seconds"], key=report["switch_seconds"].get)
    table.add_row("  slowest switch", slowest, ", ".join(f"{k} {v:.2f}" for k, v in report["switch_seconds"].items())
                  + " s (each the median of its rounds)")
    if "study_rounds_s" in report:
        table.add_row("  study: every run", ", ".join(f"{v:.2f}" for v in report["study_rounds_s"]) + " s",
                      "each a new process; the figure is their median")
    table.add_row("  study: its imports alone", f"{report['study_imports_s']:.2f} s",
                  f"{report['study_variants']} variants; python -X importtime -c 'import faceinspect.engine.study'")
    if "study_cpu_s" in report:
        table.add_row("  study: processor time", f"{report['study_cpu_s']:.2f} s",
                      "the study and its workers, user + system (the wall time follows the machine's load more)")
    p = report["projection"]
    table.add_row(
        "projection (kd-tree)", f"{p['kdtree_ms']:.2f} ms", f"brute force {p['brute_force_ms']:.2f} ms ({p['speedup']:.1f}x)"
    )
    r = report["roughness"]
    table.add_row("roughness per frame, whole head", f"{r['whole_head_ms']:.2f} ms",
                  f"trimesh {r['trimesh_whole_head_ms']:.2f} ms; lip regions only {r['lip_regions_ms']:.2f} ms")
    table.add_row("bind context (geodesics, closest)", f"{report['bind_context_s']:.3f} s", "shared by all variants")
    for row in blender_rows(report["blender"]):
        table.add_row(*row)
    for v in report["variants"]:
        table.add_row(f"  {v['letter']} {v['variant']}", f"bind {v['bind_s']:.3f} s", f"{v['per_frame_ms']:.3f} ms/frame")
    for s_ in report["reference"]:
        table.add_row(
            f"  reference: {s_['algorithm']}",
            f"{s_['speedup']:.0f}x",
            f"{s_['vertices']} vertices x {s_['frames']} frames: {s_['reference_s']:.2f} s vs {s_['vectorised_s'] * 1000:.1f} ms",
        )
    for row in report["scaling"]:
        table.add_row(f"head x{4 ** row['subdivisions']} ({row['vertices']} vertices)",
                      f"{row['per_frame_ms_median']:.3f} ms/frame",
                      f"bind {row['bind_s_median']:.2f} s, run {row['run_s_median']:.2f} s, peak {row['peak_memory_mb']:.0f} MB")
    face = report.get("face_render", {})
    if "plain_ms" in face:
        table.add_row(
            f"Face view render per frame ({face['size']})",
            f"{face['plain_ms']:.1f} ms",
            f"heat map {face['heatmap_ms']:.1f} ms, overlay {face['overlay_ms']:.1f} ms; target <= {face['target_ms']:.0f} ms",
        )
    elif face:
        table.add_row("Face view render per frame", "unavailable", face["unavailable"])
    keys = report.get("keystrokes", {})
    if "view_first_ms" in keys:
        first, again = keys["view_first_ms"], keys["view_again_ms"]
        table.add_row("cached keystroke (view switch, first visit), worst", f"{max(first.values()):.0f} ms",
                      ", ".join(f"{view} {ms:.0f}" for view, ms in first.items())
                      + f" ms; visited again: worst {max(again.values()):.0f} ms; target < {keys['target_ms']:.0f} ms")
    if "frames_step_ms" in keys:
        table.add_row("cached keystroke (frame step, key to screen)", f"{keys['frames_step_ms']:.0f} ms",
                      f"Frames view; Face view {keys['face_step_ms']:.0f} ms (worst {keys['face_step_max_ms']:.0f} ms); "
                      f"target < {keys['target_ms']:.0f} ms")
    elif keys:
        table.add_row("cached keystroke (frame step)", "unavailable", keys["unavailable"])
    table.add_row("peak memory (this process)", f"{report['peak_memory_mb']:.0f} MB", "")
    sweep = report["sweep"]
    if "skipped" in sweep:
        table.add_row("sweep", "skipped", sweep["skipped"])
        return table
    one = sweep["in_process"]
    table.add_row(f"sweep of {sweep['cells']} cells, one process", f"{one['cells_per_s']:.2f} cells/s",
                  f"{one['per_cell_s']:.3f} s per cell (scene loaded once, {one['scene_load_s']:.1f} s)")
    for key, title in (("pool_1", "local pool of 1"), ("pool_2", "local pool of 2"), ("dask_2", "local Dask cluster of 2")):
        row = sweep[key]
        table.add_row(f"  {title}", f"{row['cells_per_s']:.2f} cells/s",
                      f"overhead {row['per_cell_overhead_s']:.3f} worker-s per cell; wall {row['wall_s']:.1f} s")
    return table
