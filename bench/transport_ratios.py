#!/usr/bin/env python3
"""The medians of mtq-bench dds-throughput / dds-latency JSON lines in two
modes, and their ratio B / A, as a Markdown table:

  bench/transport_ratios.py RESULTS.jsonl A B [A_LABEL B_LABEL]

Each line carries "mode" (A or B), as bench/dds_security.sh and
bench/hosts_link.sh tag them."""
import json
import statistics
import sys


def main(path, a, b, a_label=None, b_label=None):
    rows = [json.loads(line) for line in open(path) if line.startswith("{")]

    def med(pred, key):
        v = [key(r) for r in rows if pred(r)]
        return statistics.median(v) if v else float("nan")

    print("| measure | %s (median) | %s (median) | %s / %s |"
          % (a_label or a, b_label or b, b, a))
    print("|---|---|---|---|")

    def line(name, pred, key):
        x = med(lambda r: pred(r) and r["mode"] == a, key)
        y = med(lambda r: pred(r) and r["mode"] == b, key)
        print("| %s | %.2f | %.2f | %.3f |" % (name, x, y, y / x))

    line("transitions/s into mtq-replay", lambda r: r["bench"] == "dds-throughput",
         lambda r: r["transitions_per_s"])
    for n in sorted({r["actors"] for r in rows if r["bench"] == "dds-latency"}):
        lat = lambda r, n=n: r["bench"] == "dds-latency" and r["actors"] == n
        line("policy p50 ms, %d actor(s)" % n, lat, lambda r: r["transport_ms"]["p50"])
        line("policy p99 ms, %d actor(s)" % n, lat, lambda r: r["transport_ms"]["p99"])


if __name__ == "__main__":
    main(*sys.argv[1:])
