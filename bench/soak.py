#!/usr/bin/env python3
"""Soak benchmark (not in CI): the full pipeline under SIGKILLs of every role.

  bench/soak.py [--minutes 10] [--kill-every 30] [--settle 30]
                [--config deploy/configs/soak.pbtxt] [--run-dir D] [--seed 1]

Starts the cluster with `launch/mtq up --detach` (replay, learner, two actors,
discriminator; tables small enough to fill), kills one process with SIGKILL
every ~kill-every seconds (jittered; every process in turn, in a shuffled
order, so every role is killed) and restarts it with `launch/mtq restart
ROLE:ID`, polls `launch/mtq status --json` once a second, kills nothing in the
last --settle seconds (a learner restarted just before the end would leave
flow control holding the actors' last batches past their 10 s drain), and at
the end stops the actors cleanly (SIGTERM). It reports against the goals:
  - transitions lost, counted by sequence coverage over a ledger (below,
    transitions_lost; tests/launcher/test_soak_ledger.py): every actor
    incarnation numbers its transitions from its own first_seq; the replay
    server's seq_accounting says, per incarnation, which seqs it accepted
    (evicted since or not), rejected (refused rows: unknown task, non-finite;
    explained by the store's drop kinds) or never received (gaps). Lost = the
    gaps + the rejected + the tails: the seqs an incarnation numbered beyond
    the newest the server received. An incarnation's end is the largest its
    status showed, its batch log holds (read after a SIGKILL, before the
    restart: what the restarted actor recovers and resends; checked against
    its log_recovered) or its clean stop logged. Incarnations seen in no
    status (killed before their first row) come from the log or the replay's
    ledger and are counted. Evictions and duplicates are not losses. Goal: 0.
  - learner updates lost per learner kill: the update step the killed learner
    had reached by its metrics (learner-0.jsonl, a row every 100 updates)
    minus the step the restarted one resumed from, never negative. Goal: at
    most one checkpoint interval (learner.checkpoint_every_updates).
  - policy versions monotonic, the learner's and each actor's.
Prints one PASS/FAIL line and writes soak.json and soak.log into the run folder.
"""
import argparse
import json
import os
import random
import re
import signal
import struct
import subprocess
import sys
import time
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MTQ = os.path.join(ROOT, "launch", "mtq")
STOP_LINE = re.compile(r"stopping after \d+ env steps .* seqs \[(\d+), (\d+)\)")


def mtq(*args, check=True):
    p = subprocess.run([sys.executable, MTQ] + list(args), capture_output=True, text=True,
                       env=dict(os.environ, MTQ_NO_CURRENT_LINK="1"))
    if check and p.returncode != 0:
        raise RuntimeError("mtq %s failed: %s%s" % (" ".join(args), p.stdout, p.stderr))
    return p


def status(run_dir):
    p = mtq("status", "--json", "--wait-ms", "2000", "--run-dir", run_dir, check=False)
    try:
        return {(r["role"], r["id"]): r for r in json.loads(p.stdout or "[]")}
    except json.JSONDecodeError:
        return {}


def config_value(config, field, default):
    """A number from the run config's text (the launcher validated it)."""
    with open(config) as f:
        m = re.search(r"\b%s:\s*([0-9]+)" % field, f.read())
    return int(m.group(1)) if m else default


def last_metric_step(run_dir):
    """The update_step of the learner's newest metrics row (0 without one)."""
    path = os.path.join(run_dir, "metrics", "learner-0.jsonl")
    step = 0
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                try:
                    step = json.loads(line).get("update_step", step)
                except json.JSONDecodeError:
                    pass  # a row cut by the kill
    return step


# ---------------------------------------------------------------------------
# The loss ledger. Pure functions over plain dicts, so that the loss figure
# can be tested on constructed ledgers (tests/launcher/test_soak_ledger.py).
#
# ledger: actor id -> first_seq -> incarnation, one per start of an actor
# process that numbered anything (first_seq is RestartSafeSeqBase or above
# its log's batches: a new one each start). An incarnation is
#   {"first_seq": n, "ends": {source: seq_end}, "status": bool}
# ends: the end of the last batch it numbered (logged or sent), as each
# source knows it; every source is a lower bound of the truth, so the
# largest is used:
#   "status"  its seq_end in `mtq status --json` (a poll: seconds stale when
#             the process is SIGKILLed),
#   "log"     the newest of its batches in its batch log (actor_log/actor-ID),
#             read after it is killed and before it restarts: what the
#             restarted actor recovers and resends (batches are logged before
#             they are written, and seq_end moves only after the log append),
#   "stop"    the seqs its clean stop logged (`stopping after ... seqs [a, b)`).
# "status": whether any status row showed it (one killed before its first row
# is known from its log or the replay's ledger only).
#
# accounting: the replay server's seq_accounting ({"accepted", "rejected",
# "gaps", "evicted", "incarnations": [{actor, first_seq, next_seq, accepted,
# rejected, gaps}]}), persisted through its WAL across its restarts. Per
# incarnation, accepted + rejected + gaps = next_seq - first_seq: accepted
# rows stay accepted when the table evicts them (evicted = accepted - held),
# a duplicate (seq below the actor's mark: a resend) counts nowhere.
# ---------------------------------------------------------------------------

SOURCES = ("status", "log", "stop")


def note_incarnation(ledger, actor, first_seq, source=None, seq_end=None):
    """Records that actor's incarnation first_seq exists and, with a source,
    that it numbered seqs up to seq_end (kept as the largest seen)."""
    inc = ledger.setdefault(actor, {}).setdefault(
        first_seq, {"first_seq": first_seq, "ends": {}, "status": False})
    if source == "status":
        inc["status"] = True
    if source is not None and seq_end is not None:
        inc["ends"][source] = max(inc["ends"].get(source, first_seq), seq_end)
    return inc


def known_end(inc):
    """(seq_end, source): the largest end any source knows, or (None, None)."""
    best = (None, None)
    for source in SOURCES:
        end = inc["ends"].get(source)
        if end is not None and (best[0] is None or end > best[0]):
            best = (end, source)
    return best


def transitions_lost(ledger, accounting):
    """The loss figure by sequence coverage, per incarnation and in total.

    Lost = gaps (seqs below the newest received that never arrived)
         + rejected (rows the replay refused: unknown task, non-finite values)
         + tails (seqs an incarnation numbered beyond the newest received).
    The three are disjoint ranges of seqs, so nothing counts twice; evictions
    and duplicates are not losses. An incarnation the replay knows but the
    actor side does not (no status, log or stop line) has no known end: its
    tail cannot be checked, and it is counted as such (without_end)."""
    server = {(i["actor"], i["first_seq"]): i for i in accounting.get("incarnations", [])}
    keys = set(server)
    for actor, incs in ledger.items():
        keys.update((actor, first) for first in incs)
    rows = []
    for actor, first in sorted(keys):
        inc = ledger.get(actor, {}).get(first)
        acct = server.get((actor, first))
        end, source = known_end(inc) if inc else (None, None)
        received_to = acct["next_seq"] if acct else first
        row = {"actor": actor, "first_seq": first, "seq_end": end, "end_from": source,
               "status": bool(inc and inc["status"]), "received_to": received_to,
               "accepted": acct["accepted"] if acct else 0,
               "rejected": acct["rejected"] if acct else 0,
               "gaps": acct["gaps"] if acct else 0,
               "tail": max(0, end - received_to) if end is not None else 0,
               # received past the end the actor side knows: that end is stale
               "past_end": max(0, received_to - end) if end is not None else 0,
               "consistent": acct is None or (acct["accepted"] + acct["rejected"] + acct["gaps"]
                                              == acct["next_seq"] - first)}
        rows.append(row)
    total = {k: sum(r[k] for r in rows) for k in ("gaps", "rejected", "accepted", "past_end")}
    tails = sum(r["tail"] for r in rows)
    return {
        "lost": total["gaps"] + total["rejected"] + tails,
        "gaps": total["gaps"], "rejected": total["rejected"], "tails": tails,
        "accepted": total["accepted"],
        "evicted": accounting.get("evicted") or 0,
        # numbered by the actors, each incarnation once however often resent
        "logged_or_sent": sum(r["seq_end"] - r["first_seq"] for r in rows
                              if r["seq_end"] is not None),
        "incarnations": len(rows),
        "without_status": sum(not r["status"] for r in rows),
        "without_end": sum(r["seq_end"] is None for r in rows),
        "past_end": total["past_end"],
        "inconsistent": [(r["actor"], r["first_seq"]) for r in rows if not r["consistent"]],
        "rows": rows,
    }


# The replay's drop counters by kind (docs/replay.md, replay_server/replay_store.h).
# Rows the store refused one by one: the ledger's `rejected`.
ROW_REJECTIONS = ("unknown_task", "non_finite")
# Whole batches refused before the ledger sees them (the store's absurd_length
# and wrong_dims, the service's foreign_run, wrong_role, absurd_length and
# wrong_dims): their seqs show as gaps or tails. wal_errors: not stored, tried
# again until the disk takes it (late, not lost); duplicates: resends, not lost.
BATCH_REJECTIONS = ("absurd_length", "wrong_dims", "foreign_run", "wrong_role")


def sum_drops(by_process):
    """{kind: count} over replay processes: by_process maps a process (its
    pid) to its newest counters ({kind: count}); each restart starts at 0."""
    total = {}
    for drops in by_process.values():
        for kind, n in (drops or {}).items():
            total[kind] = total.get(kind, 0) + n
    return total


def explain_rejections(rejected, store_drops):
    """The ledger's rejected rows by kind, from the store's drop counters
    summed over replay processes. unexplained: rejected rows no kind covers
    (the counters are per process; a replay killed before its status showed
    them takes its counts along). The kinds may exceed the ledger: a rejected
    row is not in the WAL, so a replay restart forgets it and the resend is
    refused again."""
    kinds = {k: store_drops.get(k, 0) for k in ROW_REJECTIONS if store_drops.get(k, 0)}
    return {"rejected": rejected, "by_kind": kinds,
            "unexplained": max(0, rejected - sum(kinds.values()))}


# The actor's batch log (storage/batch_log.h): Wal segments wal-N.seg, the
# magic "MTQWAL1\n", then records [u32 length][u32 crc32][payload] (little
# endian), each payload the CDR bytes (Fast CDR, DDS_CDR: a 4-byte
# encapsulation header, then fields aligned to their size from its end) of one
# wire::TransitionBatch (idl/mtq_wire.idl).
WAL_MAGIC = b"MTQWAL1\n"
WAL_MAX_RECORD = 1 << 20
BATCH_LOG_KEEP = 256  # TransitionPublisher::kResendBatches


def decode_batch(payload):
    """(incarnation_first_seq, first_transition_seq, count) of one logged
    TransitionBatch; incarnation_first_seq 0 for batches of builds before it."""
    if len(payload) < 4 or payload[0] != 0 or payload[1] not in (0, 1):
        raise ValueError("not a CDR encapsulation")
    e = "<" if payload[1] == 1 else ">"
    body = memoryview(payload)[4:]
    pos = 0

    def take(fmt, size):
        nonlocal pos
        pos += -pos % size
        v = struct.unpack_from(e + fmt, body, pos)[0]
        pos += size
        return v

    def skip_seq(elem):
        nonlocal pos
        n = take("I", 4)
        pos += -pos % elem + n * elem
        return n

    for _ in range(2):            # header.run_id, header.role
        n = take("I", 4)
        pos += n
    take("I", 4)                  # header.sender_id
    for _ in range(3):            # header.seq, policy_version, stamp_ns
        take("Q", 8)
    first = take("Q", 8)
    count = take("I", 4)
    take("I", 4)                  # obs_dim
    take("I", 4)                  # act_dim
    for elem in (4, 4, 4, 4, 4, 1):  # task, obs, action, reward, next_obs, terminal
        skip_seq(elem)
    if pos > len(body):
        raise ValueError("truncated batch")
    pos += -pos % 8
    incarnation = struct.unpack_from(e + "Q", body, pos)[0] if pos + 8 <= len(body) else 0
    return incarnation, first, count


def read_batch_log(log_dir, keep=BATCH_LOG_KEEP):
    """The batches a restart of the actor recovers from log_dir, oldest first,
    as (incarnation_first_seq, first_transition_seq, count): every record up
    to each segment's first torn or corrupt one (as Wal::Recover cuts it),
    the newest `keep` of them. [] without a log."""
    if not os.path.isdir(log_dir):
        return []
    names = sorted(n for n in os.listdir(log_dir) if re.fullmatch(r"wal-\d{16}\.seg", n))
    batches = []
    for name in names:
        with open(os.path.join(log_dir, name), "rb") as f:
            data = f.read()
        if data[:8] != WAL_MAGIC:
            continue
        pos = 8
        while pos + 8 <= len(data):
            length = int.from_bytes(data[pos:pos + 4], "little")
            crc = int.from_bytes(data[pos + 4:pos + 8], "little")
            payload = data[pos + 8:pos + 8 + length]
            if not 0 < length <= WAL_MAX_RECORD or len(payload) < length or \
                    zlib.crc32(payload) != crc:
                break
            pos += 8 + length
            try:
                batches.append(decode_batch(payload))
            except (ValueError, struct.error):  # the actor skips what does not decode
                pass
    return batches[-keep:] if keep else batches


def log_ends(batches):
    """{incarnation_first_seq: end of its newest logged batch} from
    read_batch_log's batches (0: a batch of an earlier build, not known)."""
    ends = {}
    for incarnation, first, count in batches:
        if incarnation:
            ends[incarnation] = max(ends.get(incarnation, 0), first + count)
    return ends


def note_log(ledger, actor, batches):
    """Adds what actor's batch log holds to the ledger; returns how many
    batches a restart recovers (its status's log_recovered)."""
    for first, end in log_ends(batches).items():
        note_incarnation(ledger, actor, first, "log", end)
    return len(batches)


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=10)
    ap.add_argument("--kill-every", type=float, default=30)
    ap.add_argument("--settle", type=float, default=30,
                    help="seconds without kills before the clean end")
    ap.add_argument("--config", default=os.path.join(ROOT, "deploy", "configs", "soak.pbtxt"))
    ap.add_argument("--run-dir")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    run_dir = os.path.abspath(args.run_dir or os.path.join(
        ROOT, "runs", "soak-" + time.strftime("%Y%m%d-%H%M%S")))
    os.makedirs(run_dir, exist_ok=True)
    log = open(os.path.join(run_dir, "soak.log"), "a")
    checkpoint_every = config_value(args.config, "checkpoint_every_updates", 10000)
    capacity = config_value(args.config, "capacity_per_task", 200000)

    def say(msg):
        line = "[%7.1fs] %s" % (time.time() - t0, msg)
        print(line, flush=True)
        log.write(line + "\n")
        log.flush()

    t0 = time.time()
    mtq("up", args.config, "--run-dir", run_dir, "--detach")
    say("cluster up in %s (%s)" % (run_dir, " ".join(sys.argv)))
    with open(os.path.join(run_dir, "cluster.json")) as f:
        actor_starts = sum(p["role"] == "actor" for p in json.load(f)["processes"])
    ledger = {}              # the loss ledger: actor id -> first_seq -> incarnation
    log_checks = []          # a killed actor's log as read here vs its restart's log_recovered
    pending_log_check = {}   # actor id -> {"read": n, "before": first_seqs known at the kill}
    store_drops, service_drops = {}, {}   # replay pid -> its newest drop counters
    learner_last_version = 0
    actor_version = {}
    version_regressions = []
    learner_kills = []       # [{"metrics_step": n, "resumed_from": m, "lost": k}]
    pending_learner = None
    kills = []
    victims = []             # the current round: every process once, shuffled
    accounting, replay = {}, {}
    max_table = 0
    next_kill = time.time() + args.kill_every * rng.uniform(0.5, 1.5)
    end = t0 + args.minutes * 60

    def note_replay(r):
        c = r.get("counters") or {}
        if c:
            store_drops[r.get("pid")] = c.get("store_dropped") or {}
            service_drops[r.get("pid")] = c.get("dropped") or {}
        return c

    def read_log(actor_id):
        return note_log(ledger, actor_id, read_batch_log(
            os.path.join(run_dir, "actor_log", "actor-%d" % actor_id)))

    try:
        while time.time() < end:
            snap = status(run_dir)
            for (role, pid_id), r in snap.items():
                c = r.get("counters") or {}
                if not c:
                    continue
                if role == "actor" and c.get("first_seq"):
                    first = c["first_seq"]
                    note_incarnation(ledger, pid_id, first, "status", c.get("seq_end", first))
                    check = pending_log_check.get(pid_id)
                    if check and first not in check["before"]:
                        # the restart's first row: it recovered what was read at the kill
                        log_checks.append({"actor": pid_id, "read": check["read"],
                                           "log_recovered": c.get("log_recovered")})
                        del pending_log_check[pid_id]
                    v = c.get("policy_version", 0)
                    if 0 < v < actor_version.get(pid_id, 0):
                        version_regressions.append(("actor:%d" % pid_id, actor_version[pid_id], v))
                    if v > 0:
                        actor_version[pid_id] = max(actor_version.get(pid_id, 0), v)
                if role == "replay":
                    replay = note_replay(r)
                    accounting = c.get("seq_accounting") or accounting
                    max_table = max([max_table] + (c.get("online_size_per_task") or []))
                if role == "learner":
                    if pending_learner is not None and c.get("resumed_from", 0) > 0:
                        k = pending_learner
                        k["resumed_from"] = c["resumed_from"]
                        k["lost"] = max(0, k["metrics_step"] - c["resumed_from"])
                        say("learner resumed from %d (its metrics had reached %d): %d updates "
                            "lost" % (c["resumed_from"], k["metrics_step"], k["lost"]))
                        pending_learner = None
                    if pending_learner is None:
                        v = c.get("policy_version", 0)
                        if v < learner_last_version:
                            version_regressions.append(("learner", learner_last_version, v))
                        learner_last_version = max(learner_last_version, v)
            if (time.time() >= next_kill and pending_learner is None and
                    time.time() < end - args.settle):
                with open(os.path.join(run_dir, "cluster.json")) as f:
                    procs = json.load(f)["processes"]
                if not victims:
                    victims = [(p["role"], p["id"]) for p in procs]
                    rng.shuffle(victims)
                role, pid_id = victims.pop()
                pid = next(p["pid"] for p in procs if (p["role"], p["id"]) == (role, pid_id))
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError:
                    pass
                while True:
                    try:
                        os.kill(pid, 0)
                        time.sleep(0.02)
                    except OSError:
                        break
                if role == "learner":
                    pending_learner = {"metrics_step": last_metric_step(run_dir)}
                    learner_kills.append(pending_learner)
                extra = ""
                if role == "actor":
                    # Dead, not restarted: its log holds what the restart will recover,
                    # the killed incarnation's true end among it (its status may be
                    # seconds behind, or never have come).
                    before = set(ledger.get(pid_id, {}))
                    n = read_log(pid_id)
                    pending_log_check[pid_id] = {"read": n, "before": set(ledger.get(pid_id, {}))}
                    new = set(ledger.get(pid_id, {})) - before
                    actor_starts += 1
                    extra = ", its log: %d batches%s" % (n, "; %d incarnation(s) never in a "
                                                         "status" % len(new) if new else "")
                mtq("restart", "%s:%d" % (role, pid_id), "--run-dir", run_dir)
                kills.append({"t": round(time.time() - t0, 1), "target": "%s:%d" % (role, pid_id)})
                say("SIGKILL %s:%d (pid %d), restarted%s" % (role, pid_id, pid, extra))
                next_kill = time.time() + args.kill_every * rng.uniform(0.5, 1.5)
            time.sleep(1)
        # Clean end: SIGTERM the actors; each logs its incarnation's seqs as it stops.
        with open(os.path.join(run_dir, "cluster.json")) as f:
            procs = json.load(f)["processes"]
        actors = [p for p in procs if p["role"] == "actor"]
        for p in actors:
            os.killpg(p["pid"], signal.SIGTERM)
        for p in actors:
            while True:
                try:
                    os.kill(p["pid"], 0)
                    time.sleep(0.05)
                except OSError:
                    break
        for p in actors:
            with open(os.path.join(run_dir, "logs", "actor-%d.log" % p["id"])) as f:
                for m in filter(None, map(STOP_LINE.search, f)):
                    note_incarnation(ledger, p["id"], int(m.group(1)), "stop", int(m.group(2)))
            read_log(p["id"])
        deadline = time.time() + 60  # the replay server takes what is still in flight
        while time.time() < deadline:
            row = status(run_dir).get(("replay", 0), {})
            replay = note_replay(row) or replay
            accounting = replay.get("seq_accounting") or accounting
            if transitions_lost(ledger, accounting)["tails"] == 0:
                break
            time.sleep(1)
        learner = status(run_dir).get(("learner", 0), {}).get("counters") or {}
    finally:
        mtq("down", "--run-dir", run_dir, check=False)
    loss = transitions_lost(ledger, accounting)
    store = sum_drops(store_drops)
    rejections = explain_rejections(loss["rejected"], store)
    batch_drops = {"store": {k: store[k] for k in BATCH_REJECTIONS if store.get(k)},
                   "service": {k: v for k, v in sum_drops(service_drops).items() if v}}
    killed_roles = sorted({k["target"].split(":")[0] for k in kills})
    updates_lost_max = max([k.get("lost", 0) for k in learner_kills] or [0])
    checks = {
        "no transition lost (gaps + rejected + tails)": loss["lost"] == 0,
        "every incarnation's end known, none received past it":
            loss["without_end"] == 0 and loss["past_end"] == 0,
        "replay ledger adds up (accepted + rejected + gaps = seqs covered)":
            not loss["inconsistent"],
        "killed actors' logs as read = what their restarts recovered":
            all(c["read"] == c["log_recovered"] for c in log_checks),
        "learner loss within one checkpoint interval (%d)" % checkpoint_every:
            updates_lost_max <= checkpoint_every and all("lost" in k for k in learner_kills),
        "policy versions monotonic": not version_regressions,
        "every role killed": set(killed_roles) >= {"actor", "replay", "learner", "discriminator"},
        "a table filled (%d)" % capacity: max_table >= capacity,
    }
    result = {
        "minutes": args.minutes, "command": " ".join(sys.argv), "kills": kills,
        "killed_roles": killed_roles,
        "actor_starts": actor_starts,
        "actor_incarnations": loss["incarnations"],
        "incarnations_without_status": loss["without_status"],
        "incarnations_without_end": loss["without_end"],
        # starts that numbered nothing anyone saw (killed before their first batch)
        "actor_starts_untraced": max(0, actor_starts - loss["incarnations"]),
        "transitions_logged_or_sent": loss["logged_or_sent"],
        "transitions_lost": loss["lost"], "lost_gaps": loss["gaps"],
        "lost_rejected": loss["rejected"], "lost_tails": loss["tails"],
        "received_past_known_end": loss["past_end"],
        "rejections": rejections,
        "batch_drops": batch_drops,
        "seq_accounting": {k: accounting.get(k) for k in ("accepted", "rejected", "gaps",
                                                          "evicted")},
        "incarnations": loss["rows"],
        "log_checks": log_checks,
        "largest_table": max_table,
        "replay_duplicates_dropped": store.get("duplicates", 0),
        "replay_wal_errors": store.get("wal_errors", 0),
        "learner_kills": learner_kills,
        "learner_updates_lost_max": updates_lost_max,
        "learner_final_update_step": learner.get("update_step"),
        "version_regressions": version_regressions,
        "checks": checks,
        "pass": all(checks.values()),
    }
    with open(os.path.join(run_dir, "soak.json"), "w") as f:
        json.dump(result, f, indent=1)
    say("result: " + json.dumps(result))
    failed = [name for name, ok in checks.items() if not ok]
    say("%s: %d of %d logged or sent transitions lost (%d gaps, %d rejected, %d tails), "
        "%d evicted, %d duplicates dropped; %d actor incarnations (%d without status); "
        "learner loss max %d updates; %d kills of %s%s" % (
            "PASS" if not failed else "FAIL", loss["lost"], loss["logged_or_sent"],
            loss["gaps"], loss["rejected"], loss["tails"], loss["evicted"],
            store.get("duplicates", 0), loss["incarnations"], loss["without_status"],
            updates_lost_max, len(kills), ",".join(killed_roles),
            "" if not failed else "; failed: " + "; ".join(failed)))
    return 0 if not failed else 1


if __name__ == "__main__":
    sys.exit(main())
