"""Benchmark, not a test (pytest collects only test_*.py): placer.suggest
called from 1 and 2 Python threads on the same room, in calls per second.

The package releases the interpreter while it works and runs each call on
its calling thread's own one-thread pool, so two threads on two idle cores
should come near twice one thread's rate (issue 25 asks for at least 1.7x).
Run it on an otherwise idle machine; figures taken beside a training run
or a build mean nothing.

    .venv/bin/python python_tests/bench_threads.py            # 1 and 2 threads
    .venv/bin/python python_tests/bench_threads.py --calls 400 --require 1.7

Each figure comes from a fresh interpreter. "cold" times the first calls of
the process (the shipped model's loading and each thread's first use
included); "warm" times calls after every thread has made a round of them.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DEFAULT_SCENE = REPO / "fixtures/scenes/rect-bedroom.json"


def child(mode: str, threads: int, calls: int, scene_path: Path, category: str) -> dict:
    """Times `calls` suggestions per thread on `threads` threads (in this process)."""
    import placer

    scene = json.loads(scene_path.read_text())
    start = threading.Barrier(threads + 1)
    done = threading.Barrier(threads + 1)
    errors: list[BaseException] = []

    def work() -> None:
        try:
            if mode == "warm":
                for _ in range(max(1, calls // 4)):
                    placer.suggest(scene, category)
            start.wait()
            for _ in range(calls):
                placer.suggest(scene, category)
        except BaseException as e:  # reported by the parent, not lost in a thread
            errors.append(e)
            start.abort()
        finally:
            try:
                done.wait()
            except threading.BrokenBarrierError:
                pass

    workers = [threading.Thread(target=work) for _ in range(threads)]
    for w in workers:
        w.start()
    try:
        start.wait()
    except threading.BrokenBarrierError:
        pass
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        done.wait()
    except threading.BrokenBarrierError:
        pass
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    for w in workers:
        w.join()
    if errors:
        raise errors[0]
    # The process's CPU time per call, every thread counted (the model runs
    # on a pool thread of each caller): where it grows with the threads,
    # the calls contend or spin; where it stays and the rate does not
    # double, they wait for each other (a lock, the interpreter) or for
    # the host.
    return {"mode": mode, "threads": threads, "calls": threads * calls, "seconds": seconds,
            "calls_per_s": threads * calls / seconds,
            "cpu_ms_per_call": 1000 * cpu / (threads * calls)}


def measure(mode: str, threads: int, args: argparse.Namespace) -> dict:
    """One figure, from a fresh interpreter."""
    cmd = [sys.executable, __file__, "--child", mode, "--threads", str(threads),
           "--calls", str(args.calls), "--scene", str(args.scene), "--category", args.category]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"bench_threads: {mode} with {threads} thread(s) failed: {p.stderr.strip()}")
    return json.loads(p.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=200, help="suggestions per thread (default 200)")
    ap.add_argument("--threads", default="1,2", help="thread counts, comma-separated (default 1,2)")
    ap.add_argument("--scene", type=Path, default=DEFAULT_SCENE, help="placer-scene/1 file")
    ap.add_argument("--category", default="nightstand")
    ap.add_argument("--require", type=float, default=None, metavar="X",
                    help="exit 1 unless the warm speed-up of the most threads over 1 is at least X")
    ap.add_argument("--child", choices=["cold", "warm"], help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.calls < 1:
        ap.error("--calls must be at least 1")
    counts = sorted({int(t) for t in args.threads.split(",")})
    if not counts or counts[0] < 1:
        ap.error("--threads: positive counts")
    if args.child:
        print(json.dumps(child(args.child, counts[0], args.calls, args.scene, args.category)))
        return

    print(f"cores: {os.cpu_count()}, RAYON_NUM_THREADS={os.environ.get('RAYON_NUM_THREADS', '(unset)')}, "
          f"{args.calls} calls per thread, {args.scene.name}, {args.category}")
    print(f"{'mode':<5} {'threads':>7} {'calls/s':>9} {'vs 1 thread':>12} {'CPU ms/call':>12}")
    speedup = {}
    for mode in ("cold", "warm"):
        base = None
        for t in counts:
            r = measure(mode, t, args)
            base = base or (r["calls_per_s"] if t == 1 else None)
            ratio = r["calls_per_s"] / base if base else float("nan")
            speedup[(mode, t)] = ratio
            print(f"{mode:<5} {t:>7} {r['calls_per_s']:>9.1f} {ratio:>11.2f}x {r['cpu_ms_per_call']:>12.2f}")
    if args.require is not None:
        got = speedup[("warm", counts[-1])]
        if not got >= args.require:
            sys.exit(f"bench_threads: warm speed-up with {counts[-1]} threads is {got:.2f}x, "
                     f"below the required {args.require}x")


if __name__ == "__main__":
    main()
