#!/usr/bin/env python3
"""Wall time of `placer serve`'s endpoints as the page calls them: the same
cases as tools/bench_suggest.py, each a POST over loopback to one running
server (warm: the model is loaded once, at start). Also the start itself
(process start to the first answer, cold: the model load counts) and the
page's files. Prints medians and 90th percentiles in milliseconds (JSON
with --json).

    python3 tools/bench_serve.py [--placer target/release/placer] [--repeats 5]
"""

import argparse
import json
import statistics
import subprocess
import time
import urllib.request
from pathlib import Path

from bench_suggest import CASES, REPO


def call(url, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url + path, data=data, headers={"Content-Type": "application/json"})
    t = time.perf_counter()
    with urllib.request.urlopen(req, timeout=120) as r:
        answer = r.read()
    return (time.perf_counter() - t) * 1000.0, answer


def summary(times):
    times = sorted(times)
    return {"median_ms": round(statistics.median(times), 1),
            "p90_ms": round(times[int(0.9 * (len(times) - 1))], 1), "calls": len(times)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--placer", default=str(REPO / "target/release/placer"))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    t0 = time.perf_counter()
    server = subprocess.Popen([a.placer, "serve", "--port", "0"], stdout=subprocess.PIPE, text=True)
    try:
        url = server.stdout.readline().split()[-1].rstrip("/")
        call(url, "/api/info")
        out = {"start_to_first_answer_ms": round((time.perf_counter() - t0) * 1000.0, 1)}
        scenes = {name: json.loads((REPO / "fixtures/scenes" / name).read_text()) for name, _ in CASES}
        suggest, execute = [], []
        for _ in range(a.repeats):
            for name, objects in CASES:
                for obj in objects:
                    body = {"scene": scenes[name], "object": obj}
                    dt, answer = call(url, "/api/suggest", body)
                    suggest.append(dt)
                    program = json.loads(answer)["program"]
                    execute.append(call(url, "/api/exec", {**body, "program": program})[0])
        out["suggest"] = summary(suggest)
        out["exec"] = summary(execute)
        out["page"] = summary([call(url, p)[0] for _ in range(a.repeats)
                               for p in ["/", "/app.js", "/draw.js", "/api.js", "/style.css"]])
    finally:
        server.kill()
        server.wait()
    print(json.dumps(out) if a.json else "\n".join(f"{k}: {v}" for k, v in out.items()))


if __name__ == "__main__":
    main()
