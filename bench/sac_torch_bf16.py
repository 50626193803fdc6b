#!/usr/bin/env python3
"""The PyTorch yardstick (../shared/peers/sac_torch_update_bench.py) under
CPU bf16 autocast: the same SAC v2 update, its Linear layers' products in
bf16 (torch.autocast("cpu", dtype=torch.bfloat16)), weights and optimizer
state fp32. The peer is run as it is, inside the autocast context, so the
update is the peer's own line for line.

  python3 bench/sac_torch_bf16.py [--peer PATH] --threads 1 --batch 256 --updates 300

Prints the peer's JSON line with "autocast": "bf16" added.
"""
import contextlib
import importlib.util
import io
import json
import os
import sys

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_PEER = os.path.join(HERE, "..", "..", "shared", "peers", "sac_torch_update_bench.py")


def main():
    argv = sys.argv[1:]
    peer = os.environ.get("MTQ_TORCH_PEER", DEFAULT_PEER)
    if argv[:1] == ["--peer"]:
        peer, argv = argv[1], argv[2:]
    spec = importlib.util.spec_from_file_location("sac_torch_peer", peer)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    sys.argv = [peer] + argv
    out = io.StringIO()
    with torch.autocast(device_type="cpu", dtype=torch.bfloat16), contextlib.redirect_stdout(out):
        mod.main()
    row = json.loads(out.getvalue().strip().splitlines()[-1])
    row["autocast"] = "bf16"
    print(json.dumps(row))


if __name__ == "__main__":
    main()
