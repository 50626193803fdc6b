#!/usr/bin/env python3
"""A learner's updates/s from its metrics file (RUN/metrics/learner-0.jsonl,
one record per 100 updates), the first record (startup, discovery) excluded.
Each record's updates_per_s covers the 100 updates since the one before (its
"t" field is too coarse to time with), so the rate is updates / the summed
time of the windows. Prints: rate, sample waits over those windows, updates.

  bench/learner_rate.py METRICS"""
import json
import sys


def main(path):
    rows = [json.loads(line) for line in open(path) if line.strip()][1:]
    n = 100 * len(rows)
    secs = sum(100.0 / r["updates_per_s"] for r in rows)
    print("%.2f %d %d" % (n / secs, rows[-1]["sample_waits"] - rows[0]["sample_waits"], n))


if __name__ == "__main__":
    main(*sys.argv[1:])
