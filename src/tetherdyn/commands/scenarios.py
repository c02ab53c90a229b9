"""``tetherdyn scenarios list | show NAME | copy NAME [DEST]``: the packaged scenarios."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from ..errors import InputError
from ..scenario import find_scenario, load_scenario, packaged_scenarios, sections


def register(sub) -> None:
    """Add the ``scenarios`` subcommand."""
    p = sub.add_parser(
        "scenarios",
        help="list, show or copy the packaged scenarios (every command takes their names)",
        description=(
            "The scenarios packaged with tetherdyn (the paper's figures, its case studies, "
            "the demo and examples). Every command that takes a scenario file also takes "
            "a packaged scenario's name (tetherdyn sweep fig14_gust_ascent). Copy one to "
            "edit it: tetherdyn scenarios copy case_study_1 my_ascent.toml."
        ),
    )
    act = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    lst = act.add_parser("list", help="names and first comment line of every scenario")
    lst.set_defaults(func=run_list)
    show = act.add_parser("show", help="print a packaged scenario's text")
    show.add_argument("name", metavar="NAME", help="packaged scenario name")
    show.set_defaults(func=run_show)
    cp = act.add_parser("copy", help="copy a packaged scenario (and the tables it reads) "
                        "to edit it")
    cp.add_argument("name", metavar="NAME", help="packaged scenario name")
    cp.add_argument("dest", nargs="?", type=Path, default=Path("."), metavar="DEST",
                    help="file (NAME.toml when DEST is a folder) or folder (default: the "
                         "current folder)")
    cp.add_argument("--overwrite", action="store_true", dest="overwrite",
                    help="replace existing files (without it an existing file is an error)")
    cp.add_argument("--force", action="store_true", dest="overwrite",
                    help=argparse.SUPPRESS)  # the earlier spelling, kept as a hidden alias
    cp.set_defaults(func=run_copy)


def packaged(name: str) -> Path:
    """The packaged scenario called ``name`` (one line listing the names if none)."""
    stem = name[:-5] if name.endswith(".toml") else name
    table = packaged_scenarios()
    if stem not in table:
        import difflib  # noqa: PLC0415

        close = difflib.get_close_matches(stem, list(table), n=3, cutoff=0.5)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise InputError(f"no packaged scenario {name!r}{hint} (tetherdyn scenarios list)")
    return table[stem]


def first_comment(path: Path) -> str:
    """The first comment line of a scenario file, without the ``#``."""
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            return line.lstrip("#").strip()
        if line.strip():
            break
    return ""


def run_list(args: argparse.Namespace) -> int:
    """Print one line per packaged scenario."""
    table = packaged_scenarios()
    width = max(map(len, table))
    for name, path in table.items():
        print(f"{name:{width}s}  {first_comment(path)}")
    return 0


def run_show(args: argparse.Namespace) -> int:
    """Print the scenario's text."""
    path = packaged(args.name)
    print(f"# {path}")
    print(path.read_text(encoding="utf-8"), end="")
    return 0


def companion_files(path: Path) -> list[str]:
    """Relative file paths the scenario reads (tables), as written in it."""
    sc = load_scenario(path)
    out = []
    for sec in sections():
        raw = sc.raw.get(sec.name, {})
        for f in sec.fields:
            if "path" in f.type.split("|") and isinstance(raw.get(f.name), str) \
                    and f.name != "directory" and not Path(raw[f.name]).is_absolute():
                out.append(raw[f.name])
    return out


def run_copy(args: argparse.Namespace) -> int:
    """Copy the scenario (and its tables, beside it) to DEST."""
    from ..results import atomic_path  # noqa: PLC0415 - not on the start-up path
    src = packaged(args.name)
    dest = args.dest / src.name if args.dest.is_dir() else args.dest
    if dest.suffix != ".toml":
        raise InputError(f"{dest}: a scenario file ends in .toml (or give a folder)")
    pairs = [(src, dest)] + [(src.parent / rel, dest.parent / rel)
                             for rel in companion_files(src)]
    if not args.overwrite:
        for _, d in pairs:
            if d.exists():
                raise InputError(f"{d} exists; give --overwrite to replace it")
    for s, d in pairs:
        with atomic_path(d) as tmp:  # whole or not at all; links and devices refused
            shutil.copyfile(s, tmp)
        print(f"wrote {d}")
    if find_scenario(args.name) == src:
        print(f"edit it, then e.g.: tetherdyn check {dest}")
    return 0
