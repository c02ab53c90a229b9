"""Run every benchmark and print its table (``make bench``)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

# One entry per benchmarks/bench_*.py (or peer_*.py) module with a main().
BENCHMARKS: list[str] = [
    "bench_rom",
    "bench_integrate",
    "bench_kernels",
    "bench_paths",
    "peer_moordyn",
    "peer_moordyn_air",
    "bench_wind",
    "bench_stability",
    "bench_reproduce",
    "bench_statics",
]


def main() -> int:
    for name in BENCHMARKS:
        print(f"\n=== {name} ===", flush=True)
        importlib.import_module(name).main()
    return 0


if __name__ == "__main__":
    sys.exit(main())
