#!/usr/bin/env python3
"""The speed targets of docs/performance.md, from two runs of `ris compare`.

    cargo run --release -p ris-cli -- compare --repeats 9 --json > run1.json
    cargo run --release -p ris-cli -- compare --repeats 9 --json > run2.json
    python3 docs/targets.py run1.json run2.json

Prints one Markdown table per target. Each cell is one run's ratio with its
spread over the run's independent blocks of repeats (the lowest and highest
block ratio). A target is met only where both runs meet it.
"""

import json
import sys


def rows(path):
    """The run's rows by (method, M, K, precision), and its settings."""
    with open(path) as f:
        run = json.load(f)
    by_key = {}
    for r in run["rows"]:
        by_key[(r["method"], r["candidates"], r["draws"], r.get("precision", "f64"))] = r
    return by_key, {k: v for k, v in run.items() if k != "rows"}


def ratio(runs, method, m, k, over, precision="f64"):
    """Per run: (ratio, low, high) of `method` over `over` at (M, K).

    `over` is a field of the row (`ratio_to_best_cdf`, `ratio_to_coin`,
    `ratio_to_ris_cdf`) or another method's name, whose ns per candidate
    divides this one's (with the spreads' extremes divided crosswise).
    """
    out = []
    for run in runs:
        row = run.get((method, m, k, precision))
        if row is None:
            return None
        if over.startswith("ratio_to_"):
            spread = row[over + "_spread"] or [row[over], row[over]]
            out.append((row[over], spread[0], spread[1]))
        else:
            base = run[(over, m, k, precision)]
            r = row["ns_per_candidate"] / base["ns_per_candidate"]
            # Against the run's baseline both have spreads; their quotient
            # is bounded by the crosswise quotients of the extremes.
            a, b = row["ratio_to_baseline_spread"], base["ratio_to_baseline_spread"]
            out.append((r, a[0] / b[1], a[1] / b[0]))
    return out


def faster(runs, methods, m, k, over):
    """Per run, the smaller ratio of `methods` (the faster of them)."""
    each = [ratio(runs, x, m, k, over) for x in methods]
    each = [e for e in each if e is not None]
    return [min((e[i] for e in each), key=lambda t: t[0]) for i in range(len(runs))]


def cell(r):
    return f"{r[0]:.2f} [{r[1]:.2f}–{r[2]:.2f}]"


def verdict(per_run, bound):
    return "met" if all(r[0] <= bound for r in per_run) else "**missed**"


def table(title, header, lines):
    print(f"{title}\n")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for line in lines:
        print("| " + " | ".join(line) + " |")
    print()


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: targets.py RUN1.json RUN2.json")
    (one, settings), (two, _) = rows(sys.argv[1]), rows(sys.argv[2])
    runs = [one, two]
    print(
        f"Two runs of `ris compare --repeats {settings['repeats']} --json`, "
        f"{settings['blocks']} blocks each, on core {settings['core']}; "
        "each cell is one run's ratio [its blocks' lowest–highest].\n"
    )
    ms = sorted({k[1] for k in one if k[0] == "reservoir" and k[2] == 1})
    lines = []
    for m in ms:
        best = faster(runs, ["reservoir", "reservoir-extend"], m, 1, "ratio_to_best_cdf")
        coin = ratio(runs, "reservoir", m, 1, "ratio_to_coin")
        f32 = ratio(runs, "reservoir-f32", m, 1, "pbrt-coin-f32", "f32")
        lines.append(
            [str(m)]
            + [cell(r) for r in best] + [verdict(best, 1.0)]
            + [cell(r) for r in coin] + [verdict(coin, 1.25)]
            + ([cell(r) for r in f32] + [verdict(f32, 1.25)] if f32 else ["", "", ""])
        )
    table(
        "K = 1: the faster of `push` and `extend` over the fastest CDF way (≤ 1.0), "
        "`push` over the naive coin (≤ 1.25), `f32` `push` over pbrt's `f32` rule (≤ 1.25)",
        ["M", "faster/CDF run 1", "run 2", "", "push/coin run 1", "run 2", "",
         "f32 push/pbrt run 1", "run 2", ""],
        lines,
    )
    for k in (4, 16):
        ms = sorted({x[1] for x in one if x[0] == "multi-extend" and x[2] == k})
        lines = []
        for m in ms:
            ext = ratio(runs, "multi-extend", m, k, "ratio_to_best_cdf")
            push = ratio(runs, "multi", m, k, "ratio_to_best_cdf")
            best = one[("multi-extend", m, k, "f64")]["best_cdf"]
            lines.append(
                [str(m), f"`{best}`"]
                + [cell(r) for r in ext] + [verdict(ext, 1.0)]
                + [cell(r) for r in push]
                + [verdict(push, 1.5) if m >= 32 else "(M < 32)"]
            )
        table(
            f"K = {k}: `multi-extend` over the best CDF way (≤ 1.0), `multi` by push "
            "over it (≤ 1.5 at M ≥ 32)",
            ["M", "best CDF way (run 1)", "extend run 1", "run 2", "", "push run 1", "run 2", ""],
            lines,
        )
    keys = sorted({(x[1], x[2]) for x in one if x[0] == "ris-reservoir"}, key=lambda t: (t[1], t[0]))
    lines = []
    for m, k in keys:
        cdf = ratio(runs, "ris-reservoir", m, k, "ratio_to_ris_cdf")
        bare = ratio(runs, "ris-reservoir", m, k, "book-bare-loop") if k == 1 and m >= 100 else None
        lines.append(
            [str(m), str(k)]
            + [cell(r) for r in cdf] + [verdict(cdf, 1.0)]
            + ([cell(r) for r in bare] + [verdict(bare, 1.2)] if bare else ["", "", ""])
        )
    table(
        "End to end on the book's problem: RIS by reservoir over RIS by CDF (≤ 1.0), "
        "and over the bare candidate loop at K = 1, M ≥ 100 (≤ 1.2)",
        ["M", "K", "reservoir/CDF run 1", "run 2", "", "reservoir/bare loop run 1", "run 2", ""],
        lines,
    )


if __name__ == "__main__":
    main()
