"""Category frequencies of synthesized rooms against real ones, per room
type, and each category's share of the KL(real || synthesized) that
`placer eval-synth` reports (same floor frequency for a missing category).

    python3 tools/synth_categories.py SYNTH.jsonl REAL.jsonl
"""

import collections
import json
import math
import sys

FLOOR = 1e-4  # placer_synth::KL_FLOOR


def frequencies(rooms, room_type):
    c = collections.Counter(
        o["category"] for r in rooms if r["room_type"] == room_type for o in r["objects"] if o["category"] != "door"
    )
    total = sum(c.values()) or 1
    return {k: v / total for k, v in c.items()}


def main(synth_path, real_path):
    synth = [json.loads(line) for line in open(synth_path)]
    real = [json.loads(line) for line in open(real_path)]
    for rt in sorted({r["room_type"] for r in real}):
        p, q = frequencies(real, rt), frequencies(synth, rt)
        print(f"{rt}: KL {sum(v * math.log(v / max(q.get(k, 0), FLOOR)) for k, v in p.items()):.4f}")
        for k in sorted(set(p) | set(q), key=lambda k: -p.get(k, 0)):
            share = p[k] * math.log(p[k] / max(q.get(k, 0), FLOOR)) if k in p else 0.0
            print(f"  {k:20s} real {p.get(k, 0):.3f} synth {q.get(k, 0):.3f} KL share {share:+.4f}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
