#!/usr/bin/env python3
"""Runs the PyTorch yardstick (shared/peers/sac_torch_update_bench.py) with
time.perf_counter replaced by time.process_time, so that its updates/s are per
CPU-second of the process, comparable with mtq-bench's CPU-time figure on a
machine shared with other jobs. Usage: torch_cpu_time.py PEER_SCRIPT [ARGS...]"""
import runpy
import sys
import time

time.perf_counter = time.process_time
sys.argv = sys.argv[1:]
runpy.run_path(sys.argv[0], run_name="__main__")
