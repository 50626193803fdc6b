"""The single-life protocol of a protocol file (deploy/protocols/single-life.yaml):
its legs (a stratum at a budget), the lives and methods each plans, what the
committed rows and the run folders already hold, running the next incomplete
leg in shards that resume, and collecting a leg's rows into the committed
folder. The report of those rows is protocol_report.py's."""
import json
import os

from . import jsonl
from .errors import LaunchError
from .lives import hard_lives_name, life_key, run_lockstep_lives
from .paths import ROOT
from .processes import raise_on_sigterm

DEFAULT = os.path.join(ROOT, "deploy", "protocols", "single-life.yaml")
METHODS = ("mt-qwale", "mt-sac-finetune", "mt-sac-frozen", "qwale-single-task",
           "mt-qwale-env-reward", "mt-qwale-uniform-weights")
DISC_METHODS = ("mt-qwale", "qwale-single-task", "mt-qwale-uniform-weights")
STRATUM_FIELDS = {"id": str, "title": str, "prior": str, "config": str, "masking": str,
                  "methods": list, "waves": list, "disc_only": bool, "screen_trials": int,
                  "compare": list, "rows_from": str, "precision": str}
PRECISIONS = ("fp32", "bf16")  # single_life.precision; "auto" would vary with the machine
WAVE_FIELDS = {"tasks": list, "per_task": int, "first": int}


class Protocol:
    """A loaded protocol file: its settings, strata by id and legs in order."""

    def __init__(self, path, doc):
        self.path = path
        self.doc = doc
        self.strata = {s["id"]: s for s in doc["strata"]}
        self.legs = [parse_leg(text) for text in doc["legs"]]
        self.rows_dir = os.path.join(ROOT, doc["rows"])
        self.runs_dir = os.path.join(ROOT, doc["runs"])

    def budgets(self, sid):
        """The budgets of stratum sid's legs, in order."""
        return [b for s, b in self.legs if s == sid]

    def leg_name(self, sid, budget):
        return "%s-%d" % (sid, budget)

    def rows_file(self, sid, budget):
        return os.path.join(self.rows_dir, self.leg_name(sid, budget), "lives.jsonl")

    def run_dir(self, sid, budget):
        return os.path.join(self.runs_dir, self.leg_name(sid, budget))


def parse_leg(text):
    sid, _, budget = text.partition("@")
    return sid, int(budget)


def load(path=DEFAULT):
    """The protocol file at path, checked; LaunchError names file, line and
    field of the first problem."""
    import yaml  # here: the container image, which runs no protocol, has no python3-yaml
    try:
        with open(path) as f:
            text = f.read()
        doc = yaml.safe_load(text)
        lines = _lines(yaml.compose(text))
    except OSError as e:
        raise LaunchError("protocol: cannot read %s: %s" % (path, e.strerror))
    except yaml.YAMLError as e:
        raise LaunchError("protocol: %s: %s" % (path, e))

    def fail(field, message):
        line = lines.get(field) or lines.get(field.rsplit(".", 1)[0]) or 0
        raise LaunchError("protocol: %s:%d: %s: %s" % (path, line, field, message))

    _check(doc, fail)
    return Protocol(path, doc)


def _lines(node, prefix=""):
    """Field path ("strata[0].waves[1].per_task") -> 1-based line, from yaml's nodes."""
    import yaml
    out = {prefix: node.start_mark.line + 1} if prefix else {}
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            out.update(_lines(v, "%s.%s" % (prefix, k.value) if prefix else k.value))
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            out.update(_lines(v, "%s[%d]" % (prefix, i)))
    return out


def _check(doc, fail):
    if not isinstance(doc, dict):
        fail("protocol", "not a mapping")
    for field in ("rows", "runs", "legs", "strata", "frozen_salt", "jobs", "statistics"):
        if field not in doc:
            fail(field, "missing")
    for field in ("report", "title"):
        if not isinstance(doc.get(field, ""), str):
            fail(field, "a string")
    ids = set()
    for i, s in enumerate(doc["strata"]):
        _check_stratum(s, "strata[%d]" % i, fail)
        ids.add(s["id"])
    for i, leg in enumerate(doc["legs"]):
        sid, _, budget = str(leg).partition("@")
        if sid not in ids or not budget.isdigit() or int(budget) <= 0:
            fail("legs[%d]" % i, "'%s' is not STRATUM@BUDGET of a stratum here" % leg)
    for sid in ids:
        budgets = [b for s, b in map(parse_leg, map(str, doc["legs"])) if s == sid]
        if budgets != sorted(budgets) or len(budgets) > 2:
            fail("legs", "stratum %s: at most two budgets, the shorter first" % sid)


def _check_stratum(s, at, fail):
    for field, kind in STRATUM_FIELDS.items():
        if field in s and not isinstance(s[field], kind):
            fail("%s.%s" % (at, field), "must be a %s" % kind.__name__)
    for field in ("id", "prior", "config", "masking", "methods", "waves"):
        if field not in s:
            fail("%s.%s" % (at, field), "missing")
    if s.get("precision", "fp32") not in PRECISIONS:
        fail(at + ".precision", "one of " + ", ".join(PRECISIONS))
    # A method of another precision's rows (rows_from) is named METHOD@PRECISION.
    arms = set(METHODS) | {"%s@%s" % (m, s["precision"]) for m in METHODS if "precision" in s}
    if "compare" in s and (len(s["compare"]) != 2 or not set(s["compare"]) <= arms):
        fail(at + ".compare", "two methods (METHOD@%s for this stratum's own rows)" %
             s.get("precision", "PRECISION"))
    unknown = set(s) - set(STRATUM_FIELDS)
    if unknown:
        fail("%s.%s" % (at, sorted(unknown)[0]), "unknown field")
    if s["masking"] not in ("on", "off"):
        fail(at + ".masking", "on or off")
    for j, m in enumerate(s["methods"]):
        if m not in METHODS:
            fail("%s.methods[%d]" % (at, j), "unknown method '%s'" % m)
    for j, w in enumerate(s["waves"]):
        if not isinstance(w, dict) or set(w) - set(WAVE_FIELDS):
            fail("%s.waves[%d]" % (at, j), "a wave has tasks, per_task and first only")
        if "per_task" in w and (not isinstance(w["per_task"], int) or w["per_task"] <= 0):
            fail("%s.waves[%d].per_task" % (at, j), "a positive integer")


# --- lives and rows ----------------------------------------------------------

def hard_file(stratum):
    return os.path.join(ROOT, stratum["prior"], hard_lives_name(stratum["masking"]))


def read_hard(path):
    """(header, [life]) of a hard-life file, each life {task, seed, masking}."""
    lines = list(jsonl.rows(path))
    if not lines or "hard_lives" not in lines[0]:
        raise LaunchError("protocol: %s is not a hard-life file (no header)" % path)
    return lines[0], lines[1:]


def stratum_lives(stratum, lives):
    """The stratum's lives in wave order: each wave the first per_task lives
    of each of its tasks (every task, all lives, where unsaid), in the file's
    order, at most `first` of them; a life of an earlier wave is not repeated."""
    out, seen = [], set()
    for index, wave in enumerate(stratum["waves"]):
        tasks = wave.get("tasks")
        per_task = wave.get("per_task")
        first = wave.get("first")
        taken, in_wave = {}, 0
        for life in lives:
            if tasks is not None and life["task"] not in tasks:
                continue
            taken[life["task"]] = taken.get(life["task"], 0) + 1
            if per_task is not None and taken[life["task"]] > per_task:
                continue
            key = (life["task"], life["seed"], life["masking"])
            if key not in seen and (first is None or in_wave < first):
                seen.add(key)
                in_wave += 1
                out.append(dict(life, wave=index))
    return out


def row_key(life, method, proto, stratum):
    """The key the life's row of method will have (lives.life_key)."""
    row = {"task": life["task"], "method": method, "masking": life["masking"],
           "seed": life["seed"]}
    if stratum.get("disc_only") and method in DISC_METHODS:
        row["reward"] = "disc"
    if method == "mt-sac-frozen":
        row["action_salt"] = proto.doc["frozen_salt"]
    return life_key(row)


def rows_of(paths):
    """{key: row} of the rows of these JSON-lines files, the first of a key kept."""
    out = {}
    for path in paths:
        if os.path.exists(path):
            for r in jsonl.rows(path):
                out.setdefault(life_key(r), r)
    return out


def committed(proto, sid, budget):
    return rows_of([proto.rows_file(sid, budget)])


def in_run_folder(proto, sid, budget):
    results = os.path.join(proto.run_dir(sid, budget), "results")
    files = sorted(os.listdir(results)) if os.path.isdir(results) else []
    return rows_of([os.path.join(results, f) for f in files
                    if f.startswith("lives") and f.endswith(".jsonl")])


def plan(proto, sid, budget):
    """[(life, method)] the leg runs, or None while the stage before it is
    incomplete (its extension depends on what that stage left unsolved).
    At the first budget every life runs every method; at the second each
    method reruns the lives its first-stage row did not solve."""
    stratum = proto.strata[sid]
    path = hard_file(stratum)
    if not os.path.exists(path):
        return None  # a goal-hidden stratum before its screen
    lives = stratum_lives(stratum, read_hard(path)[1])
    budgets = proto.budgets(sid)
    pairs = [(life, m) for life in lives for m in stratum["methods"]]
    if budget == budgets[0]:
        return pairs
    first = committed(proto, sid, budgets[0])
    out = []
    for life, m in pairs:
        row = first.get(row_key(life, m, proto, stratum))
        if row is None:
            return None
        if not row["success"]:
            out.append((life, m))
    return out


# --- running a leg -----------------------------------------------------------

def next_leg(proto):
    """The first leg, in the file's order, with lives to run that have no
    committed row: (sid, budget, pending pairs); None when all are done.
    A leg that cannot be planned yet (its first stage unfinished) is skipped."""
    for sid, budget in proto.legs:
        pairs = plan(proto, sid, budget)
        if pairs is None and proto.strata[sid]["masking"] == "on" and \
                not os.path.exists(hard_file(proto.strata[sid])):
            return sid, budget, None  # its screen comes first
        if pairs is None:
            continue
        done = committed(proto, sid, budget)
        stratum = proto.strata[sid]
        pending = [(l, m) for l, m in pairs if row_key(l, m, proto, stratum) not in done]
        if pending:
            return sid, budget, pending
    return None


def base_argv(proto, stratum, run_dir, budget):
    argv = ["--config", os.path.join(ROOT, stratum["config"]), "--run-dir", run_dir,
            "--prior-dir", os.path.join(ROOT, stratum["prior"]), "--masking", stratum["masking"],
            "--max-steps", str(budget), "--frozen-salt", str(proto.doc["frozen_salt"]),
            "--log-level", "info"]
    if "precision" in stratum:
        argv += ["--precision", stratum["precision"]]
    return argv + (["--disc-only"] if stratum.get("disc_only") else [])


def write_lives_file(path, header, lives):
    """A hard-life file of exactly these lives (the runner's --lives input)."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(json.dumps(header) + "\n")
        for life in lives:
            f.write(json.dumps({k: life[k] for k in ("task", "seed", "masking")}) + "\n")
    os.replace(tmp, path)


def seed_run_folder(proto, sid, budget):
    """The leg's run folder, its results holding the committed rows (as
    lives-committed.jsonl) so that the runner skips those lives."""
    run_dir = proto.run_dir(sid, budget)
    results = os.path.join(run_dir, "results")
    os.makedirs(results, exist_ok=True)
    rows = committed(proto, sid, budget)
    with open(os.path.join(results, "lives-committed.jsonl.tmp"), "w") as f:
        for r in rows.values():
            f.write(json.dumps(r, separators=(",", ":")) + "\n")
    os.replace(os.path.join(results, "lives-committed.jsonl.tmp"),
               os.path.join(results, "lives-committed.jsonl"))
    return run_dir


def run_leg(proto, sid, budget, pending, jobs):
    """The pending lives of the leg, one runner per method group (methods
    that share their lives run together), then its rows collected."""
    stratum = proto.strata[sid]
    run_dir = seed_run_folder(proto, sid, budget)
    header = read_hard(hard_file(stratum))[0]
    groups = {}
    for life, m in pending:
        groups.setdefault(m, []).append(life)
    by_lives = {}
    for m, lives in groups.items():
        ident = tuple((l["task"], l["seed"]) for l in lives)
        by_lives.setdefault(ident, (lives, []))[1].append(m)
    for lives, methods in by_lives.values():
        path = os.path.join(run_dir, "lives-%s.jsonl" % "+".join(methods))
        write_lives_file(path, header, lives)
        print("mtq: protocol: leg %s@%d: %d lives x %s on %d cores" % (
            sid, budget, len(lives), ",".join(methods), jobs), flush=True)
        argv = base_argv(proto, stratum, run_dir, budget) + [
            "--lives", path, "--methods", ",".join(methods)]
        run_lockstep_lives(argv, jobs)
        collect(proto, sid, budget)


def screen(proto, sid, jobs):
    """A goal-hidden stratum's screen: the frozen prior over screen_trials
    candidates a task, its failures written beside the prior."""
    stratum = proto.strata[sid]
    run_dir = os.path.join(proto.runs_dir, "%s-screen" % sid)
    budget = max(proto.budgets(sid))
    argv = ["--config", os.path.join(ROOT, stratum["config"]), "--run-dir", run_dir,
            "--prior-dir", os.path.join(ROOT, stratum["prior"]), "--masking", stratum["masking"],
            "--max-steps", str(budget), "--trials", str(stratum.get("screen_trials", 40)),
            "--screen", "--hard-lives", hard_file(stratum), "--log-level", "info"]
    tasks = [t for w in stratum["waves"] for t in w.get("tasks", [])]
    if tasks and all("tasks" in w for w in stratum["waves"]):
        argv += ["--tasks", ",".join(dict.fromkeys(tasks))]  # only the tasks its waves take
    print("mtq: protocol: screening %s (%s, masking %s)" % (sid, stratum["prior"],
                                                          stratum["masking"]), flush=True)
    run_lockstep_lives(argv, jobs)


def collect(proto, sid, budget):
    """Rows of the leg's run folder that the committed file lacks, appended
    to it (each life once); rows of another budget or prior are refused.
    Returns how many were added."""
    stratum = proto.strata[sid]
    prior = read_hard(hard_file(stratum))[0]["prior"]
    have = committed(proto, sid, budget)
    new = []
    for key, row in in_run_folder(proto, sid, budget).items():
        if key in have:
            continue
        if row.get("max_steps") != budget or row.get("prior") != prior:
            raise LaunchError("protocol: %s: row %s is of budget %s and prior %s, not %d and %s" % (
                proto.run_dir(sid, budget), key, row.get("max_steps"), row.get("prior"),
                budget, prior))
        new.append(row)
    if new:
        path = proto.rows_file(sid, budget)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "a") as f:
            for r in new:
                f.write(json.dumps(r, separators=(",", ":")) + "\n")
    return len(new)


def status(proto):
    """[dict] per leg: planned, done (committed), in the run folder only,
    remaining, and the committed rows' wall seconds."""
    out = []
    for sid, budget in proto.legs:
        pairs = plan(proto, sid, budget)
        done = committed(proto, sid, budget)
        running = in_run_folder(proto, sid, budget)
        entry = {"leg": "%s@%d" % (sid, budget), "title": proto.strata[sid].get("title", ""),
                 "committed": len(done), "wall_s": sum(r.get("wall_s", 0) for r in done.values())}
        if pairs is None:
            waits = "its screen" if not os.path.exists(hard_file(proto.strata[sid])) else \
                "its first stage"
            entry.update(planned=None, remaining=None, uncommitted=0, waits_for=waits)
        else:
            keys = [row_key(l, m, proto, proto.strata[sid]) for l, m in pairs]
            entry.update(planned=len(keys), remaining=sum(k not in done for k in keys),
                         uncommitted=sum(k in running and k not in done for k in keys))
        out.append(entry)
    return out


def cmd_protocol(args):
    """launch/mtq protocol status|run|collect|report [--protocol FILE]."""
    proto = load(args.protocol or DEFAULT)
    if args.action == "status":
        for e in status(proto):
            planned = "?" if e["planned"] is None else e["planned"]
            remaining = "after " + e["waits_for"] if e["remaining"] is None else e["remaining"]
            print("%-10s %-60s planned %-4s committed %-4s uncommitted %-4s remaining %s "
                  "(%.1f core-h committed)" % (e["leg"], e["title"][:60], planned, e["committed"],
                                               e["uncommitted"], remaining, e["wall_s"] / 3600))
        return 0
    if args.action == "collect":
        for sid, budget in proto.legs:
            if os.path.isdir(proto.run_dir(sid, budget)):
                n = collect(proto, sid, budget)
                print("mtq: protocol: %s@%d: %d rows added to %s" % (
                    sid, budget, n, os.path.relpath(proto.rows_file(sid, budget), ROOT)))
        return 0
    if args.action == "report":
        from .protocol_report import write_report
        return write_report(proto)
    raise_on_sigterm()
    jobs = args.jobs or proto.doc["jobs"]
    while True:
        leg = next_leg(proto)
        if leg is None:
            print("mtq: protocol: every leg is complete")
            return 0
        sid, budget, pending = leg
        if pending is None:
            screen(proto, sid, jobs)
            continue
        run_leg(proto, sid, budget, pending, jobs)
        if args.one_leg:
            return 0
