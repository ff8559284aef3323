"""The Python package's call overhead: the same render through the Rust library, the Python
binding (`tprf.render`) and the CLI (`tprf render`, a process per call, JSON on stdout).

Worlds: the seed's two-wall world and a 100-interface stack (partial interfaces with dyadic
R = k/256, T = 1 − R, gaps 1–1000 from a fixed seed, behind a virtual interface at 0 so that
the emitter at 1/2 and the observer at 1/4 lie inside), each in f64 and exact mode.

    cargo build --release --bin tprf --example call_overhead
    python examples/python/bench_overhead.py [--repeats 20] [--out DIR]

Prints a Markdown table (the README's) and writes DIR/bench_overhead.json (default out/).
Times are the median of the repeats, wall clock, on whatever else the machine is doing.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import subprocess
import time
from pathlib import Path

import tprf

ROOT = Path(__file__).resolve().parents[2]
CLI = ROOT / "target" / "release" / "tprf"
LIB = ROOT / "target" / "release" / "examples" / "call_overhead"


def stack_world(n: int = 100, seed: int = 1) -> dict:
    rng = random.Random(seed)
    x = 0
    interfaces = [{"position": 0, "type": "virtual"}]
    for _ in range(n):
        x += rng.randint(1, 1000)
        k = rng.randint(1, 255)
        interfaces.append({"position": x, "type": "partial",
                           "from_left": {"reflectance": f"{k}/256",
                                         "transmittance": f"{256 - k}/256"}})
    return {"name": f"random {n}-interface stack", "interfaces": interfaces,
            "emitters": [{"position": "1/2", "to_right": 1}],
            "observers": [{"name": "front", "position": "1/4", "from_right": 1}]}


def median_seconds(f, repeats: int) -> float:
    f()  # warm up
    s = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        s.append(time.perf_counter() - t0)
    return statistics.median(s)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--out", type=Path, default=ROOT / "out")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for exe in (CLI, LIB):
        if not exe.is_file():
            raise SystemExit(f"{exe} missing: cargo build --release --bin tprf "
                             "--example call_overhead")
    stack_path = args.out / "bench-stack-100.json"
    stack_path.write_text(json.dumps(stack_world()))
    cases = [
        ("seed two walls", ROOT / "examples" / "worlds" / "seed-two-walls.json", "40", 64),
        ("100-interface stack", stack_path, "20000", 12),
    ]
    rows = []
    for name, path, horizon, bounces in cases:
        world = tprf.World.from_json(path)
        for mode in ("f64", "exact"):
            exact = mode == "exact"
            lib = json.loads(subprocess.run(
                [str(LIB), str(path), horizon, str(bounces), mode, str(args.repeats)],
                check=True, capture_output=True, text=True).stdout)
            r = tprf.render(world, horizon=horizon, bounces=bounces, exact=exact)
            terms = sum(len(o) for o in r)
            if terms != lib["terms"]:
                raise SystemExit(f"{name} {mode}: Python rendered {terms} terms, "
                                 f"the library {lib['terms']}")
            py = median_seconds(lambda: tprf.render(world, horizon=horizon, bounces=bounces,
                                                    exact=exact), args.repeats)
            cli_args = [str(CLI), "render", str(path), "--horizon", horizon, "--bounces",
                        str(bounces), "--no-steady"] + ([] if exact else ["--f64"])
            cli = median_seconds(lambda: subprocess.run(cli_args, check=True,
                                                        capture_output=True),
                                 max(3, args.repeats // 4))
            rows.append({"world": name, "mode": mode, "terms": terms,
                         "rust": lib["median"], "python": py, "cli": cli})
    (args.out / "bench_overhead.json").write_text(json.dumps(rows, indent=2))
    print("| world | mode | terms | Rust library | Python `tprf.render` | CLI `tprf render` |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['world']} | {r['mode']} | {r['terms']} | {r['rust'] * 1e3:.3f} ms | "
              f"{r['python'] * 1e3:.3f} ms ({r['python'] / r['rust']:.1f}×) | "
              f"{r['cli'] * 1e3:.1f} ms ({r['cli'] / r['rust']:.0f}×) |")


if __name__ == "__main__":
    main()
