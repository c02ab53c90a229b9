"""``tetherdyn rom``: finite elements against the one-mode model and WKB (paper Figs. 2-5)."""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from ..progress import progress_bar
from ..results import atomic_path
from ..rom import DISCREPANCIES, discrepancy_table
from ..scenario import comparison_from_scenario, load_scenario
from ._common import (
    MODEL_SECTIONS,
    OUTPUT_RULE,
    RUN_SECTIONS,
    add_mesh_option,
    add_output_option,
    add_quiet_option,
    check_positive,
    output_folder,
    print_written,
    scenario_name,
    writes_files,
)


def register(sub) -> None:
    """Add the ``rom`` subcommand."""
    p = sub.add_parser(
        "rom",
        help="compare the finite elements with the one-mode model and WKB asymptotics",
        description=(
            "Run the scenario's finite-element model from its initial state (normally the "
            "first mode) and compare it with the one-mode reduced-order model and its WKB "
            "asymptotics: tip response and envelopes (paper Fig. 2), first natural "
            "frequency (Fig. 3), first mode shape (Fig. 4) and first-mode energy (Fig. 5). "
            "Writes four PNG figures and a CSV table of the discrepancies, and prints the "
            "table."
        ),
        epilog=OUTPUT_RULE,
    )
    p.add_argument("scenarios", type=Path, nargs="+", metavar="SCENARIO",
                   help="scenario file(s) or packaged scenario names; one set of figures "
                        "and one table row each")
    add_output_option(p, "SCENARIO_{envelope,frequency,mode_shape,energy}.png and "
                         "SCENARIO_discrepancies.csv (rom_discrepancies.csv for several "
                         "scenarios, whose default folder is ./tetherdyn-out/rom/)")
    add_mesh_option(p)
    add_quiet_option(p, "no progress bar, no table")
    p.set_defaults(func=writes_files(run, outputs=planned_outputs,
                                     uses=(*MODEL_SECTIONS, *RUN_SECTIONS, "rom")))


FIGURES = ("envelope", "frequency", "mode_shape", "energy")
"""The figures of each scenario (``SCENARIO_<figure>.png``; paper Figs. 2-5)."""


def _folder_and_table(args: argparse.Namespace) -> tuple[list[str], Path, Path]:
    names = [scenario_name(path) for path in args.scenarios]
    folder = output_folder(args.out, names[0] if len(names) == 1 else "rom")
    table = folder / ("rom_discrepancies.csv" if len(names) > 1
                      else f"{names[0]}_discrepancies.csv")
    return names, folder, table


def planned_outputs(args: argparse.Namespace) -> list[Path]:
    """The files the run writes: four figures per scenario and the table."""
    names, folder, table = _folder_and_table(args)
    return [*(folder / f"{name}_{key}.png" for name in names for key in FIGURES), table]


def run(args: argparse.Namespace) -> int:
    """Run the comparisons; exit status 0."""
    from ..plots import comparison_figures, save_figure  # noqa: PLC0415 - imports matplotlib
    check_positive("--mesh", args.mesh)
    rows: dict[str, dict[str, float]] = {}
    written: list[Path] = []
    names, folder, table = _folder_and_table(args)
    scenarios = [load_scenario(path) for path in args.scenarios]
    for name, scenario in zip(names, scenarios, strict=True):
        with progress_bar(description=f"rom {name}", quiet=args.quiet) as cb:
            c = comparison_from_scenario(scenario, mesh=args.mesh, callback=cb)
        rows[name] = c.discrepancies
        figs = comparison_figures(c, title=f"{name}: {c.deployment.description}")
        for key in FIGURES:
            written.append(save_figure(figs[key], folder / f"{name}_{key}.png"))
    with atomic_path(table) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", *DISCREPANCIES])
        for name, d in rows.items():
            w.writerow([name, *(f"{d[k]:.6g}" for k in DISCREPANCIES)])
    written.append(table)
    if not args.quiet:
        print(discrepancy_table(rows))
        print_written(*written)
    return 0
