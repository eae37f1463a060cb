#!/usr/bin/env python3
"""Issue 25's targets over seeds: `ris render --method all` once per seed.

    python3 docs/seeds.py 4 target/release/ris --frames 8 --motion \
        --reuse-m 8 --shadow-ray-ns 300 --out target/seeds.png

runs the given `ris render` flags with `--method all --json --seed s` for
s = 1 … N (at least 2), one run after the other, and prints, for the rows
at equal time, each method's last-frame MSE as the mean over the seeds
with its standard deviation and range, and the two target ratios per seed
(spatiotemporal reuse over light sampling, ≤ 0.05, and over plain RIS,
≤ 0.3) with their mean and range. A ratio is a target met only when its
largest value over the seeds meets it. Every number is one run's
measurement on the machine it ran on.
"""

import json
import statistics
import subprocess
import sys


def run(ris, flags, seed):
    """The equal-time rows of one seed's run, by method."""
    cmd = [ris, "render", "--method", "all", "--json", "--seed", str(seed)] + flags
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(cmd)}: exit {out.returncode}\n{out.stderr}")
    rows = json.loads(out.stdout)["rows"]
    return {r["method"]: r for r in rows if r["equal"] == "time"}


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    seeds, ris, flags = int(sys.argv[1]), sys.argv[2], sys.argv[3:]
    if seeds < 2:
        sys.exit("at least 2 seeds, for a spread")
    runs = [run(ris, flags, s) for s in range(1, seeds + 1)]
    methods = list(runs[0])
    print(f"ris render --method all {' '.join(flags)}, seeds 1 to {seeds}, equal time per frame")
    print(f"{'method':<16}{'MSE mean':>12}{'std dev':>12}{'lowest':>12}{'highest':>12}")
    for m in methods:
        mse = [r[m]["mse"] for r in runs]
        print(f"{m:<16}{statistics.mean(mse):>12.4g}{statistics.stdev(mse):>12.4g}"
              f"{min(mse):>12.4g}{max(mse):>12.4g}")
    for over, bound in (("is", 0.05), ("ris", 0.3)):
        ratios = [r["spatiotemporal"]["mse"] / r[over]["mse"] for r in runs]
        met = "met" if max(ratios) <= bound else "missed"
        cells = " ".join(f"{x:.3f}" for x in ratios)
        print(f"spatiotemporal / {over}: {cells}; mean {statistics.mean(ratios):.3f}, "
              f"range {min(ratios):.3f}-{max(ratios):.3f} (target <= {bound}: {met})")


if __name__ == "__main__":
    main()
