"""mitransient against tprf's exact histogram: L1 error against sample count.

Renders the stack of examples/worlds/mitsuba-stack.json with mitransient (transient Mitsuba 3,
CPU / LLVM variant) at several sample counts, compares every render with the exact histogram
tprf computes, and plots the L1 relative error against the number of camera samples beside
the error an unbiased renderer must have under the binomial model of the exported scene (the
"exact line", from the exact histogram alone). It also measures the global scale factor
Σ rendered / Σ exact at the largest sample count, and the render times used in the README's
benchmark.

    pip install ".[mitsuba,plot]"          # tprf, mitsuba, mitransient, matplotlib
    python examples/python/mitransient_convergence.py [--max-samples 1e8] [--out DIR]

Writes DIR/mitransient_convergence.png and DIR/mitransient_convergence.json (default DIR:
out/). The figure shipped in assets/ was made with the defaults on the project's 2-core
machine.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

import tprf
import tprf.mitsuba as tm

ROOT = Path(__file__).resolve().parents[2]
BINS = ("25/16", "1/4", 40)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-samples", type=float, default=1.6e8,
                    help="camera samples of the largest render (default 1.6e8)")
    ap.add_argument("--out", type=Path, default=ROOT / "out")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    world = tprf.World.from_json(ROOT / "examples" / "worlds" / "mitsuba-stack.json")
    t0 = time.perf_counter()
    ref = tm.reference(world, bins=BINS)
    exact_seconds = time.perf_counter() - t0
    # The exact histogram alone, as the Rust library computes it (no scene building).
    t0 = time.perf_counter()
    reps = 20
    for _ in range(reps):
        tprf.measure(world, BINS, exact=True)
    measure_seconds = (time.perf_counter() - t0) / reps

    pixels2 = ref.pixels * ref.pixels
    tm.load_mitsuba()
    tm.render(ref, spp=16, seed=10_000)  # compile Dr.Jit's kernels once, outside the timings
    rows = []
    spp = 16
    max_spp = int(args.max_samples) // pixels2
    while spp <= max_spp:
        r = tm.render(ref, spp=spp, seed=args.seed + 1000 * len(rows), spp_per_pass=8192)
        c = tm.compare(ref, r)
        rows.append({"spp": spp, "samples": r.samples, "seconds": r.seconds, "l1": c.l1,
                     "expected_l1": tm.expected_l1(ref, r.samples), "chi2": c.chi2,
                     "dof": c.dof, "p_value": c.p_value,
                     "disagreeing": [d.bin for d in c.disagreeing],
                     "scale": float(r.histogram.sum() / ref.histogram.sum())})
        print(f"spp {spp:>8} N = {r.samples:>11}: {c.summary()}; {r.seconds:.2f} s", flush=True)
        spp *= 4

    last = rows[-1]
    p = float(ref.histogram.sum() / float(ref.sample_weight))
    scale_sigma = math.sqrt((1 - p) / (p * last["samples"]))
    # Render time to reach an L1 error, from the measured rate and the binomial model
    # (L1 ∝ 1/√N, fitted to the exact line).
    rate = last["samples"] / last["seconds"]
    l1_at = {n: tm.expected_l1(ref, n) for n in (10 ** 4, 10 ** 8)}
    c = l1_at[10 ** 8] * math.sqrt(10 ** 8)
    need = {str(target): (c / target) ** 2 for target in (1e-2, 1e-3)}
    summary = {
        "world": ref.world, "bins": [str(b) for b in ref.bins], "pixels": ref.pixels,
        "exact_seconds_with_export": exact_seconds, "exact_seconds_measure": measure_seconds,
        "samples_per_second": rate, "rows": rows,
        "scale": last["scale"], "scale_sigma": scale_sigma,
        "samples_needed": need,
        "seconds_needed": {k: v / rate for k, v in need.items()},
        "measured": {"1e-2": next((r for r in rows if r["l1"] <= 1e-2), None),
                     "1e-3": next((r for r in rows if r["l1"] <= 1e-3), None)},
    }
    (args.out / "mitransient_convergence.json").write_text(json.dumps(summary, indent=2))
    print(f"scale factor at N = {last['samples']}: {last['scale']:.6f} ± {scale_sigma:.1e} "
          f"(1σ, binomial)")
    print(f"exact histogram: {measure_seconds * 1e3:.2f} ms (tprf.measure), "
          f"{exact_seconds * 1e3:.2f} ms with the export")
    for k in need:
        print(f"L1 = {k}: ~{need[k]:.3g} samples, ~{need[k] / rate:.3g} s of mitransient "
              f"= {need[k] / rate / measure_seconds:.3g} × tprf's exact histogram")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = np.array([r["samples"] for r in rows], dtype=float)
    grid = np.logspace(math.log10(n[0]) - 0.3, math.log10(n[-1]) + 0.3, 60)
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    ax.loglog(grid, [tm.expected_l1(ref, int(g)) for g in grid], "k-",
              label="exact line: an unbiased renderer's L1 error (from tprf's exact histogram)")
    ax.loglog(n, [r["l1"] for r in rows], "o", color="tab:red",
              label="mitransient (llvm_ad_mono) against tprf's exact histogram")
    for y, txt in ((1e-2, "1%"), (1e-3, "0.1%")):
        ax.axhline(y, color="0.7", lw=0.8, ls="--")
        ax.text(grid[0], y * 1.08, txt, color="0.4", fontsize=8)
    ax.set_xlabel("camera samples N (spp × pixels)")
    ax.set_ylabel("L1 relative error  Σ|rendered − exact| / Σ exact")
    ax.set_title(f"{ref.world}: {ref.bins[2]} bins of width {ref.bins[1]} from {ref.bins[0]}; "
                 f"scale {last['scale']:.5f} ± {scale_sigma:.1e} (1σ)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.25)
    fig.tight_layout()
    fig.savefig(args.out / "mitransient_convergence.png")
    print(f"wrote {args.out / 'mitransient_convergence.png'}")


if __name__ == "__main__":
    main()
