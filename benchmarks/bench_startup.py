"""Start-up time of the command line and of ``import tetherdyn``, as whole processes.

Each command runs as a fresh process (the console script's own code, ``from
tetherdyn.cli import main; sys.exit(main())``), 7 times; min and median wall time. With
``OLD_SRC`` (default ``/tmp/startup-old/src``, made by ``git worktree add
/tmp/startup-old HEAD``) present, the same commands also run on that code
(``PYTHONPATH=OLD_SRC``), side by side.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

RUNS = 7
OLD_SRC = Path(os.environ.get("TETHERDYN_OLD_SRC", "/tmp/startup-old/src"))
NEW_SRC = Path(__file__).resolve().parents[1] / "src"
CLI = "import sys; from tetherdyn.cli import main; sys.exit(main())"
COMMANDS = {
    "tetherdyn --version": ["-c", CLI, "--version"],
    "tetherdyn plan --target-elevation 12km --rate 1.2":
        ["-c", CLI, "plan", "--target-elevation", "12km", "--rate", "1.2"],
    'python -c "import tetherdyn"': ["-c", "import tetherdyn"],
}


def _times(args: list[str], src: Path) -> list[float]:
    env = dict(os.environ, PYTHONPATH=str(src))
    env.pop("EAGER_IMPORT", None)
    subprocess.run([sys.executable, *args], env=env, capture_output=True, check=True)  # warm
    out = []
    for _ in range(RUNS):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *args], env=env, capture_output=True, check=True)
        out.append(time.perf_counter() - t0)
    return out


def main() -> None:
    codes = {"now": NEW_SRC}
    if (OLD_SRC / "tetherdyn").is_dir():
        codes = {"before": OLD_SRC, **codes}
    else:
        print(f"(no previous code at {OLD_SRC}: `git worktree add {OLD_SRC.parent} HEAD` "
              "to time it alongside)")
    print(f"Whole-process wall time [s], {RUNS} runs each (min / median):")
    head = f"{'command':<52}" + "".join(f"{name + ' min':>12}{name + ' median':>14}"
                                        for name in codes)
    print(head)
    print("-" * len(head))
    for label, args in COMMANDS.items():
        row = f"{label:<52}"
        for src in codes.values():
            t = _times(args, src)
            row += f"{min(t):>12.3f}{statistics.median(t):>14.3f}"
        print(row, flush=True)


if __name__ == "__main__":
    main()
