"""`make bench`: run every bench/bench_*.py and write bench/out/results.json.

Each bench module defines ``run(ctx) -> list[dict]``. An entry is one benchmark:
    {"name": str, "unit": str, "median": float, "spread": {"p10":..,"p90":..} or {"iqr":..},
     "n": int, "reference": {"name": str, "median": float} (optional),
     "ratio": float (optional, reference/ours or as "ratio_definition" says),
     "ratio_definition": str (optional), "target": str (optional), "notes": str (optional)}
Ours and the reference are measured side by side in the same run (the machine is shared and
noisy): quote medians and ratios, not single times. ``ctx`` carries the repo root and the
``--quick`` flag (fewer repetitions, for smoke runs).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import platform
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "bench" / "out" / "results.json"


@dataclass
class BenchContext:
    root: Path
    quick: bool


def summarize(samples, unit: str, name: str, **extra) -> dict:
    """A bench entry from repeated measurements: median, p10/p90 and IQR."""
    a = np.asarray(samples, dtype=float)
    p10, p25, p50, p75, p90 = np.percentile(a, [10, 25, 50, 75, 90])
    entry = {
        "name": name,
        "unit": unit,
        "median": float(p50),
        "n": int(a.size),
        "spread": {"p10": float(p10), "p90": float(p90), "iqr": float(p75 - p25)},
    }
    entry.update(extra)
    return entry


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (smoke run)")
    ap.add_argument(
        "--only",
        nargs="*",
        default=None,
        help="run only bench modules whose name contains one of these",
    )
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT / "bench"))
    ctx = BenchContext(ROOT, args.quick)
    results, failures = [], []
    for path in sorted((ROOT / "bench").glob("bench_*.py")):
        if args.only and not any(s in path.stem for s in args.only):
            continue
        print(f"== {path.stem}", flush=True)
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        t0 = time.monotonic()
        try:
            spec.loader.exec_module(module)
            entries = module.run(ctx)
        except Exception:
            traceback.print_exc()
            failures.append(path.stem)
            continue
        for e in entries:
            e.setdefault("module", path.stem)
            print(
                f"   {e['name']}: median {e['median']:.6g} {e['unit']}"
                + (f", ratio {e['ratio']:.3g}" if "ratio" in e else ""),
                flush=True,
            )
        results.extend(entries)
        print(f"   ({time.monotonic() - t0:.1f} s)", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    doc = {
        "machine": {"python": platform.python_version(), "platform": platform.platform()},
        "created_unix": time.time(),
        "failed_modules": failures,
        "results": results,
    }
    args.out.write_text(json.dumps(doc, indent=2))
    print(f"wrote {args.out} ({len(results)} entries, {len(failures)} failed modules)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
