"""The measurements of docs/python.md: ``ris.sample`` against
``numpy.random.Generator.choice(p=...)`` on one core, and ``ris.dask`` on
2 worker processes against 1, with the memory peak of each.

Each measurement runs in a fresh process of its own, so that its memory
peak (the kernel's VmHWM) is its own: the peak is stated above the
process's resident size once its input exists (the weights, for the
in-memory methods). Times are the best of ``--repeat`` runs.

Run from the repository root, pinned to one core:

    taskset -c 0 target/python-venv/bin/python python/bench/bench.py

(`--n`, `--k` and `--repeat` change the sizes; the defaults are the
issue's 10^8 float64 weights and k = 10^4.)

With ``--file DIR`` it measures weights read from files instead, the data
that does not fit a worker's memory limit: it writes the weights once as
one ``.npy`` file and as a stack of ``.npy`` blocks (``dask.array``'s
``to_npy_stack``, blocks of ``--block`` weights) under DIR, then times
``ris.sample`` over a fresh memory map of the one file in one process
against ``ris.dask.reservoir`` over the memory-mapped stack on 1 and 2
worker processes (600 MiB memory limit each), every run reading the
files from the page cache. DIR is removed afterwards.
"""

import argparse
import contextlib
import json
import subprocess
import sys
import time


def status(field: str) -> int:
    """A field of /proc/self/status in bytes (VmRSS, VmHWM)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    raise KeyError(field)


def weights(n: int):
    import numpy as np

    return np.random.default_rng(1).random(n)


def best(run, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return min(times)


@contextlib.contextmanager
def cluster(workers: int):
    """A client of a fresh local cluster of ``workers`` worker processes,
    one thread and a 600 MiB memory limit each."""
    from distributed import Client, LocalCluster

    with LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        memory_limit="600MiB",
        silence_logs=40,
    ) as local, Client(local) as client:
        yield client


def time_reservoir(job, repeat: int) -> float:
    """The best of ``repeat`` computes of a lazy ``ris.dask.reservoir``,
    after one that warms the workers."""
    job.compute()
    return best(lambda: job.compute(), repeat)


def worker_peak(client) -> dict:
    """The largest worker's memory peak (VmHWM), and the limit."""
    peaks = client.run(lambda: status("VmHWM"))
    return {"worker_peak_bytes": max(peaks.values()), "memory_limit_bytes": 600 << 20}


def file_backed(method: str, n: int, k: int, repeat: int, folder: str, block: int) -> dict:
    """One measurement over the weights in files under ``folder``."""
    import os

    import numpy as np

    out = {"method": method, "n": n, "k": k, "block": block}
    if method == "ris-file":
        import ris

        path = os.path.join(folder, "weights.npy")

        def run():
            # A fresh map on every run: its page faults are part of the read.
            ris.sample(np.load(path, mmap_mode="r"), k, seed=0)

        run()
        out["seconds"] = best(run, repeat)
        out["peak_bytes"] = status("VmHWM")
    else:
        import dask.array as da

        import ris.dask as rd

        workers = int(method.split("-")[2])
        with cluster(workers) as client:
            x = da.from_npy_stack(os.path.join(folder, "stack"), mmap_mode="r")
            out["seconds"] = time_reservoir(rd.reservoir(x, k, seed=0, block=block), repeat)
            out.update(worker_peak(client))
    out["ns_per_weight"] = out["seconds"] * 1e9 / n
    return out


def write_files(folder: str, n: int, block: int) -> None:
    """The weights of ``weights(n)`` as one ``.npy`` file and as a stack
    of blocks, under ``folder``."""
    import os

    import dask.array as da
    import numpy as np

    os.makedirs(folder)
    w = weights(n)
    np.save(os.path.join(folder, "weights.npy"), w)
    da.to_npy_stack(os.path.join(folder, "stack"), da.from_array(w, chunks=block), axis=0)


def one(method: str, n: int, k: int, repeat: int) -> dict:
    """One measurement, in this process."""
    import numpy as np

    out = {"method": method, "n": n, "k": k}
    if method in ("ris", "numpy", "numpy-given-p"):
        w = weights(n)
        base = status("VmRSS")
        if method == "ris":
            import ris

            ris.sample(w, k, seed=0)  # loads the module and warms the pages
            out["seconds"] = best(lambda: ris.sample(w, k, seed=0), repeat)
        elif method == "numpy":
            g = np.random.default_rng(0)
            # choice needs probabilities that sum to 1: the division is part of it.
            out["seconds"] = best(lambda: g.choice(n, size=k, p=w / w.sum()), repeat)
        else:
            p = w / w.sum()
            base = status("VmRSS")
            g = np.random.default_rng(0)
            out["seconds"] = best(lambda: g.choice(n, size=k, p=p), repeat)
        out["extra_peak_bytes"] = status("VmHWM") - base
    else:
        # The Dask runs: the weights are made on the workers, block by block
        # (a seeded generator per block), never whole in one process.
        import dask.array as da

        import ris.dask as rd

        workers = int(method.split("-")[1])
        block = 1 << 24  # 128 MiB of float64 per task, within the 600 MiB limit
        with cluster(workers) as client:
            x = da.random.default_rng(1).random(n, chunks=block)
            out["seconds"] = time_reservoir(rd.reservoir(x, k, seed=0, block=block), repeat)
            made = da.random.default_rng(1).random(n, chunks=block).sum()
            out["generate_only_seconds"] = best(lambda: made.compute(), repeat)
            out.update(worker_peak(client))
    out["ns_per_weight"] = out["seconds"] * 1e9 / n
    return out


def fresh_runs(methods, a, extra: list) -> list:
    """Each of ``methods`` measured by ``--one`` in a fresh process (so that
    its memory peak is its own), with the sizes of ``a`` and ``extra``
    arguments: their rows."""
    rows = []
    for method in methods:
        cmd = [sys.executable, __file__, "--one", method, "--n", str(a.n), "--k", str(a.k),
               "--repeat", str(a.repeat)] + extra
        r = subprocess.run(cmd, capture_output=True, text=True, check=True)
        rows.append(json.loads(r.stdout.strip().splitlines()[-1]))
    return rows


def table(rows: list, peak: str) -> None:
    """The rows' seconds, ns per weight and memory peak (the row's ``peak``
    field, or a worker's)."""
    print(f"{'method':<16}{'seconds':>10}{'ns/weight':>12}{'peak MiB':>12}")
    for r in rows:
        mib = r.get(peak, r.get("worker_peak_bytes", 0)) / 2**20
        print(f"{r['method']:<16}{r['seconds']:>10.3f}{r['ns_per_weight']:>12.3f}{mib:>12.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10**8)
    parser.add_argument("--k", type=int, default=10**4)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--file", help="measure weights read from files in this new folder")
    parser.add_argument("--block", type=int, default=5 * 10**7,
                        help="weights per block of the file stack (with --file)")
    parser.add_argument("--one", help=argparse.SUPPRESS)
    a = parser.parse_args()
    if a.one and a.file:
        print(json.dumps(file_backed(a.one, a.n, a.k, a.repeat, a.file, a.block)))
        return
    if a.one:
        print(json.dumps(one(a.one, a.n, a.k, a.repeat)))
        return
    if a.file:
        files(a)
        return
    rows = fresh_runs(("ris", "numpy", "numpy-given-p", "dask-1", "dask-2"), a, [])
    by = {r["method"]: r for r in rows}
    print(f"n = {a.n:.0e} float64 weights, k = {a.k}, best of {a.repeat}")
    print("peak: above the weights in memory (ris, numpy); a worker's whole peak (dask)")
    table(rows, "extra_peak_bytes")
    print(f"ris.sample is {by['numpy']['seconds'] / by['ris']['seconds']:.1f}x numpy choice(p=w/sum(w)), "
          f"{by['numpy-given-p']['seconds'] / by['ris']['seconds']:.1f}x choice with p given")
    d1, d2 = by["dask-1"], by["dask-2"]
    print(f"dask: 2 workers {d1['seconds'] / d2['seconds']:.2f}x 1 worker; "
          f"making the weights alone takes {d1['generate_only_seconds']:.3f} s (1) and "
          f"{d2['generate_only_seconds']:.3f} s (2); worker peaks {d1['worker_peak_bytes'] / 2**20:.0f} "
          f"and {d2['worker_peak_bytes'] / 2**20:.0f} MiB under a 600 MiB limit")
    print(json.dumps(rows))


def files(a) -> None:
    """The file-backed measurements of ``--file``, each in a fresh process."""
    import shutil

    write_files(a.file, a.n, a.block)
    try:
        rows = fresh_runs(("ris-file", "dask-file-1", "dask-file-2"), a,
                          ["--file", a.file, "--block", str(a.block)])
    finally:
        shutil.rmtree(a.file)
    by = {r["method"]: r for r in rows}
    print(f"n = {a.n:.0e} float64 weights read from files, k = {a.k}, blocks of {a.block}, "
          f"best of {a.repeat}")
    print("peak: the process's whole peak, the mapped file pages included")
    table(rows, "peak_bytes")
    one_process, d1, d2 = by["ris-file"], by["dask-file-1"], by["dask-file-2"]
    print(f"dask on 2 workers: {one_process['seconds'] / d2['seconds']:.2f}x one process's "
          f"throughput, {d1['seconds'] / d2['seconds']:.2f}x 1 worker's")
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
