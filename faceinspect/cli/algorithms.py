"""``faceinspect algorithms``: the registry's algorithms, weight systems and parameters."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rich.table import Table


def register(sub: argparse._SubParsersAction) -> None:
    sub.add_parser("algorithms", help="list the algorithms, weight systems and their parameters")


def algorithms_table() -> Table:
    """The registry as a table whose cells wrap and never cut: one parameter a line and a word too
    long for a narrow terminal folded onto the next line rather than ending in an ellipsis."""
    from rich import box
    from rich.table import Table

    from faceinspect.algorithms import NEEDS_EXTRA, REGISTRY, parameters_of
    from faceinspect.algorithms.blender import BLENDER_ALGORITHMS

    rows = [(name, cls.title, "yes" if cls.weightable else "no",
             "\n".join(f"{p.name}={p.default}" for p in parameters_of(name))) for name, cls in REGISTRY.items()]
    rows += [(cls.name, cls.title, "no", f"needs the '{NEEDS_EXTRA[cls.name]}' extra")
             for cls in BLENDER_ALGORITHMS if cls.name in NEEDS_EXTRA]
    table = Table(title="algorithms", box=box.SIMPLE_HEAD, pad_edge=False)
    table.add_column("name", overflow="fold")
    table.add_column("title", overflow="fold", max_width=20)  # the parameters need the room more
    table.add_column("weights", overflow="fold")
    table.add_column("parameters", overflow="fold")
    for row in rows:
        table.add_row(*row)
    return table


def run(args: argparse.Namespace) -> int:
    from rich.console import Console

    from faceinspect.algorithms import NEEDS_EXTRA, WEIGHT_SYSTEMS
    from faceinspect.io.blender import INSTALL

    Console().print(algorithms_table())
    if NEEDS_EXTRA:
        print(f"not installed: {', '.join(NEEDS_EXTRA)}; to add them: {INSTALL}")
    print("weight systems: " + ", ".join(WEIGHT_SYSTEMS))
    return 0
