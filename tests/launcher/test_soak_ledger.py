"""bench/soak.py's loss figure over constructed ledgers: a gap, a lost tail, an
eviction, a duplicate, a rejection and an incarnation without a status, each
beside its positive control (the same ledger without the fault), and the
actor batch log reader the killed incarnations' ends come from."""
import importlib.util
import os
import struct
import zlib

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
_spec = importlib.util.spec_from_file_location("soak", os.path.join(REPO, "bench", "soak.py"))
soak = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(soak)

A = 1_700_000_000_000_000  # a first_seq (RestartSafeSeqBase: microseconds)
B = A + 90_000_000         # the next incarnation's, 90 s later


def acct(actor, first, next_seq, rejected=0, gaps=0):
    """One incarnation's account as the replay's seq_accounting shows it."""
    return {"actor": actor, "first_seq": first, "next_seq": next_seq,
            "accepted": next_seq - first - rejected - gaps, "rejected": rejected, "gaps": gaps}


def accounting(*incs, evicted=0):
    return {"accepted": sum(i["accepted"] for i in incs),
            "rejected": sum(i["rejected"] for i in incs),
            "gaps": sum(i["gaps"] for i in incs), "evicted": evicted,
            "incarnations": list(incs)}


def ledger_of(*entries):
    """entries: (actor, first_seq, source, seq_end)."""
    ledger = {}
    for actor, first, source, end in entries:
        soak.note_incarnation(ledger, actor, first, source, end)
    return ledger


def clean_run():
    """Actor 0: incarnation A killed at 1000 seqs (its log says so), B stopped
    cleanly at 500; the replay received all of it."""
    ledger = ledger_of((0, A, "status", A + 1000), (0, A, "log", A + 1000),
                       (0, B, "status", B + 450), (0, B, "stop", B + 500))
    return ledger, [acct(0, A, A + 1000), acct(0, B, B + 500)]


def test_clean_run_loses_nothing():
    ledger, incs = clean_run()
    loss = soak.transitions_lost(ledger, accounting(*incs))
    assert (loss["lost"], loss["gaps"], loss["rejected"], loss["tails"]) == (0, 0, 0, 0)
    assert loss["logged_or_sent"] == 1500
    assert loss["incarnations"] == 2 and loss["without_status"] == 0
    assert loss["without_end"] == 0 and loss["past_end"] == 0 and not loss["inconsistent"]


def test_a_gap_is_loss():
    ledger, _ = clean_run()
    # 50 seqs of A never arrived, below the newest received
    loss = soak.transitions_lost(ledger, accounting(acct(0, A, A + 1000, gaps=50),
                                                    acct(0, B, B + 500)))
    assert (loss["lost"], loss["gaps"], loss["tails"]) == (50, 50, 0)
    # control: the same ledger without the gap
    loss = soak.transitions_lost(ledger, accounting(acct(0, A, A + 1000), acct(0, B, B + 500)))
    assert loss["lost"] == 0


def test_a_lost_tail_is_loss_and_the_log_end_not_the_stale_status_counts():
    # A was SIGKILLed with its status 2 s old (seq_end A + 900) and its log at
    # A + 1000; the replay received up to A + 950: 50 lost at the tail.
    ledger = ledger_of((0, A, "status", A + 900), (0, A, "log", A + 1000))
    loss = soak.transitions_lost(ledger, accounting(acct(0, A, A + 950)))
    assert (loss["lost"], loss["tails"], loss["gaps"]) == (50, 50, 0)
    assert loss["rows"][0]["end_from"] == "log"
    # the stale status alone would have hidden the loss, and says so as past_end
    stale = ledger_of((0, A, "status", A + 900))
    loss = soak.transitions_lost(stale, accounting(acct(0, A, A + 950)))
    assert loss["lost"] == 0 and loss["past_end"] == 50
    # control: the restart resent the logged tail, the replay has it all
    loss = soak.transitions_lost(ledger, accounting(acct(0, A, A + 1000)))
    assert loss["lost"] == 0 and loss["past_end"] == 0


def test_an_incarnation_the_replay_never_heard_of_loses_its_whole_range():
    ledger = ledger_of((1, A, "log", A + 200))
    loss = soak.transitions_lost(ledger, accounting())
    assert loss["tails"] == 200 and loss["lost"] == 200
    loss = soak.transitions_lost(ledger, accounting(acct(1, A, A + 200)))
    assert loss["lost"] == 0


def test_an_eviction_is_not_loss():
    ledger, incs = clean_run()
    # the tables hold 300 of the 1500 accepted: 1200 evicted, accepted unchanged
    loss = soak.transitions_lost(ledger, accounting(*incs, evicted=1200))
    assert loss["lost"] == 0 and loss["evicted"] == 1200 and loss["accepted"] == 1500
    # control: with a gap beside the eviction the loss is the gap, no more, no less
    loss = soak.transitions_lost(ledger, accounting(acct(0, A, A + 1000, gaps=7),
                                                    acct(0, B, B + 500), evicted=1200))
    assert loss["lost"] == 7


def test_a_duplicate_is_neither_loss_nor_counted_twice():
    ledger, incs = clean_run()
    # The restart of A's actor resent A's last 256 batches: the replay dropped
    # them as duplicates (they count in no account), and the log read at two
    # kills holds A's batches twice: the ledger keeps the largest end, once.
    for _ in range(2):
        soak.note_incarnation(ledger, 0, A, "log", A + 1000)
    loss = soak.transitions_lost(ledger, accounting(*incs))
    assert loss["lost"] == 0 and loss["logged_or_sent"] == 1500 and loss["accepted"] == 1500
    batches = [(A, A + 950, 50), (B, B, 50), (A, A + 950, 50)]  # a resent batch logged again
    assert soak.log_ends(batches) == {A: A + 1000, B: B + 50}
    # control: a double count would break the replay's identity, and is flagged
    doubled = dict(acct(0, A, A + 1000), accepted=1000 + 256 * 50)
    loss = soak.transitions_lost(ledger, accounting(doubled, incs[1]))
    assert loss["inconsistent"] == [(0, A)]
    assert not soak.transitions_lost(ledger, accounting(*incs))["inconsistent"]


def test_a_rejection_is_loss_and_explained_by_its_kind():
    ledger, _ = clean_run()
    loss = soak.transitions_lost(ledger, accounting(acct(0, A, A + 1000, rejected=3),
                                                    acct(0, B, B + 500)))
    assert (loss["lost"], loss["rejected"], loss["gaps"], loss["tails"]) == (3, 3, 0, 0)
    # two replay processes' drop counters (a restart starts them at 0)
    store = soak.sum_drops({101: {"non_finite": 2, "duplicates": 500},
                            202: {"unknown_task": 1, "duplicates": 40}})
    assert store == {"non_finite": 2, "unknown_task": 1, "duplicates": 540}
    why = soak.explain_rejections(loss["rejected"], store)
    assert why == {"rejected": 3, "by_kind": {"non_finite": 2, "unknown_task": 1},
                   "unexplained": 0}
    # a kind that does not cover a rejection leaves it unexplained
    assert soak.explain_rejections(3, {"non_finite": 2})["unexplained"] == 1
    # control: the same ledger without the rejection
    loss = soak.transitions_lost(ledger, accounting(acct(0, A, A + 1000), acct(0, B, B + 500)))
    assert loss["lost"] == 0 and loss["rejected"] == 0
    assert soak.explain_rejections(0, {"duplicates": 540})["by_kind"] == {}


def test_an_incarnation_without_a_status_is_counted_and_its_tail_checked():
    # B was killed before its first status row: its log (read at the kill)
    # knows it, ending at B + 100; the replay received B's first 60.
    ledger = ledger_of((0, A, "status", A + 1000), (0, A, "log", A + 1000),
                       (0, B, "log", B + 100))
    incs = [acct(0, A, A + 1000), acct(0, B, B + 60)]
    loss = soak.transitions_lost(ledger, accounting(*incs))
    assert loss["without_status"] == 1 and loss["incarnations"] == 2
    assert loss["tails"] == 40 and loss["lost"] == 40
    # control: the restart after it resent B's log, the replay has all of B
    loss = soak.transitions_lost(ledger, accounting(acct(0, A, A + 1000), acct(0, B, B + 100)))
    assert loss["lost"] == 0 and loss["without_status"] == 1
    # control: with a status row it is not counted as without one
    soak.note_incarnation(ledger, 0, B, "status", B + 50)
    assert soak.transitions_lost(ledger, accounting(*incs))["without_status"] == 0


def test_an_incarnation_only_the_replay_knows_has_no_end_to_check():
    ledger, incs = clean_run()
    C = B + 90_000_000
    loss = soak.transitions_lost(ledger, accounting(*incs, acct(0, C, C + 50)))
    assert loss["without_status"] == 1 and loss["without_end"] == 1 and loss["lost"] == 0
    # control: its log read at the kill gives it an end
    soak.note_incarnation(ledger, 0, C, "log", C + 50)
    loss = soak.transitions_lost(ledger, accounting(*incs, acct(0, C, C + 50)))
    assert loss["without_end"] == 0 and loss["without_status"] == 1 and loss["lost"] == 0


# --- the actor's batch log (storage/batch_log.h): what the soak reads at a kill ---

def cdr_batch(incarnation, first, count, run_id="soak", role="actor", added_field=True):
    """A wire::TransitionBatch as Fast CDR (DDS_CDR, little endian) writes it."""
    body = bytearray()

    def put(fmt, v, size):
        body.extend(b"\0" * (-len(body) % size))
        body.extend(struct.pack("<" + fmt, v))

    for s in (run_id, role):
        b = s.encode() + b"\0"
        put("I", len(b), 4)
        body.extend(b)
    put("I", 3, 4)                         # sender_id
    for v in (7, 1, 123456789):            # seq, policy_version, stamp_ns
        put("Q", v, 8)
    put("Q", first, 8)
    for v in (count, 39, 4):
        put("I", v, 4)
    for n, fmt in ((count, "i"), (count * 39, "f"), (count * 4, "f"), (count, "f"),
                   (count * 39, "f")):
        put("I", n, 4)
        for _ in range(n):
            put(fmt, 0, 4)
    put("I", count, 4)                     # terminal: octets
    body.extend(b"\1" * count)
    if added_field:
        put("Q", incarnation, 8)
    return b"\x00\x01\x00\x00" + bytes(body)


def record(payload, crc=None):
    return (struct.pack("<II", len(payload), zlib.crc32(payload) if crc is None else crc)
            + payload)


@pytest.mark.parametrize("count", [1, 3, 50])
def test_decode_batch_reads_the_seqs(count):
    assert soak.decode_batch(cdr_batch(B, B + 150, count)) == (B, B + 150, count)
    # a batch logged before incarnation_first_seq existed: 0, not known
    assert soak.decode_batch(cdr_batch(B, A + 5, count, added_field=False)) == (0, A + 5, count)


def test_read_batch_log_stops_at_a_torn_record_and_keeps_the_newest(tmp_path):
    d = tmp_path / "actor-0"
    d.mkdir()
    seg0 = soak.WAL_MAGIC + b"".join(record(cdr_batch(A, A + 50 * i, 50)) for i in range(4))
    (d / ("wal-%016d.seg" % 0)).write_bytes(seg0)
    good = record(cdr_batch(B, B, 50))
    bad_crc = record(cdr_batch(B, B + 50, 50), crc=1)
    after = record(cdr_batch(B, B + 100, 50))  # behind the corrupt one: cut, as Wal::Recover does
    (d / ("wal-%016d.seg" % 1)).write_bytes(soak.WAL_MAGIC + good + bad_crc + after)
    (d / ("wal-%016d.seg" % 2)).write_bytes(soak.WAL_MAGIC + good[:-3])  # torn by the kill
    (d / "not-a-segment").write_bytes(b"junk")
    batches = soak.read_batch_log(str(d))
    assert batches == [(A, A + 50 * i, 50) for i in range(4)] + [(B, B, 50)]
    assert soak.log_ends(batches) == {A: A + 200, B: B + 50}
    assert soak.read_batch_log(str(d), keep=2) == [(A, A + 150, 50), (B, B, 50)]
    ledger = {}
    assert soak.note_log(ledger, 0, batches) == 5
    assert {f: i["ends"] for f, i in ledger[0].items()} == {A: {"log": A + 200},
                                                          B: {"log": B + 50}}
    assert not ledger[0][A]["status"]
    assert soak.read_batch_log(str(tmp_path / "none")) == []
