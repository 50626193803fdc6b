"""`mtq monitor`: the whole cluster at a glance, live, in the terminal.

The feed is `mtq-status --follow` (every process's latest mtq/status, one JSON
line a second, from any host of the cluster); the run folder's metrics files
add what status does not carry (losses, alpha, success per task) when the
monitor runs on the host that writes them. Model keeps the history and derives
rates and alerts; render() turns it into lines; run_dashboard() paints them
with curses. The monitor only reads: it takes no part in flow control.
"""
import collections
import curses
import json
import os
import subprocess
import threading
import time

from .errors import LaunchError
from .paths import binary, current_run
from .processes import run_tool

SILENT_AFTER_S = 2.0    # a process whose status is older than this (4 periods) is silent
RATE_WINDOW_S = 5.0     # rates are over the last few seconds of history
SUCCESS_EPISODES = 20   # success per task over this many of its last episodes
SPARK = "▁▂▃▄▅▆▇█"
# One transition on the wire: obs, next obs (39 floats each), action (4),
# reward (float), task (int32), terminal (byte).
TRANSITION_BYTES = (39 + 39 + 4 + 1 + 1) * 4 + 1


def sparkline(values, lo=0.0, hi=1.0):
    if not values:
        return ""
    span = (hi - lo) or 1.0
    return "".join(SPARK[min(len(SPARK) - 1, max(0, int((v - lo) / span * (len(SPARK) - 1) + 0.5)))]
                   for v in values)


def drop_total(counters):
    """Every drop and rejection a process counts (dropped, store_dropped,
    dropped_*, seq_accounting.rejected)."""
    total = 0
    for k, v in counters.items():
        if k.startswith("dropped") or k == "store_dropped":
            if isinstance(v, dict):
                total += sum(x for x in v.values() if isinstance(x, (int, float)))
    total += counters.get("seq_accounting", {}).get("rejected", 0)
    return total


class MetricsTail:
    """New lines of one JSON-lines file since the last read (a cut last line
    waits for its end)."""

    def __init__(self, path):
        self.path, self.offset, self.partial = path, 0, ""

    def read(self):
        try:
            with open(self.path, "r", errors="replace") as f:
                f.seek(self.offset)
                chunk = f.read()
                self.offset = f.tell()
        except OSError:
            return []
        text = self.partial + chunk
        lines = text.split("\n")
        self.partial = lines.pop()
        rows = []
        for line in lines:
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(row, dict):
                rows.append(row)
        return rows


class Model:
    """What the dashboard shows, from status snapshots and metrics rows."""

    def __init__(self, run_dir=None, config=None, clock=time.time):
        self.run_dir, self.config, self.clock = run_dir, config or {}, clock
        self.statuses = {}  # (role, id) -> latest status row
        self.history = collections.defaultdict(lambda: collections.deque(maxlen=64))
        self.cpu = {}       # pid -> (t, ticks, percent)
        self.learner_row = {}
        self.episodes = collections.defaultdict(lambda: collections.deque(maxlen=200))
        self.tails = {}
        self.snapshots = 0
        self.last_snapshot_t = None  # when the feed last spoke
        self.feed_error = ""         # set by the feed's owner when mtq-status is gone

    # --- input -------------------------------------------------------------
    def add_snapshot(self, rows, t=None):
        t = self.clock() if t is None else t
        self.snapshots += 1
        self.last_snapshot_t = t
        for r in rows:
            key = (r.get("role", "?"), int(r.get("id", 0)))
            self.statuses[key] = r
            self.history[key].append((t, r.get("counters", {})))
            self._sample_cpu(r.get("pid", 0), r.get("host", ""), t)

    def add_metrics_row(self, name, row):
        if name.startswith("learner-"):
            self.learner_row = row
        elif (name.startswith("actor-") and "task" in row and "success" in row
              and not row.get("expert")):  # the scripted experts' episodes are not the policy's
            self.episodes[row["task"]].append(bool(row["success"]))

    def read_metrics(self):
        if not self.run_dir:
            return
        folder = os.path.join(self.run_dir, "metrics")
        try:
            names = sorted(n for n in os.listdir(folder) if n.endswith(".jsonl"))
        except OSError:
            return
        for n in names:
            if n.startswith(("learner-", "actor-")):
                tail = self.tails.setdefault(n, MetricsTail(os.path.join(folder, n)))
                for row in tail.read():
                    self.add_metrics_row(n, row)

    def _sample_cpu(self, pid, host, t):
        if not pid or (host and host != os.uname().nodename):
            return
        try:
            with open("/proc/%d/stat" % pid) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            ticks = int(fields[11]) + int(fields[12])  # utime + stime
        except (OSError, IndexError, ValueError):
            self.cpu.pop(pid, None)
            return
        hz = os.sysconf("SC_CLK_TCK")
        prev = self.cpu.get(pid)
        percent = None
        if prev and t > prev[0]:
            percent = 100.0 * (ticks - prev[1]) / hz / (t - prev[0])
        elif prev:
            percent = prev[2]
        self.cpu[pid] = (t, ticks, percent)

    # --- derived -----------------------------------------------------------
    def feed_age(self):
        """Seconds since the last snapshot (0 before the first)."""
        return 0.0 if self.last_snapshot_t is None else max(0.0, self.clock() - self.last_snapshot_t)

    def age(self, status):
        """A process's status age now: as of its snapshot, plus the time the
        feed has been quiet since (a dead feed must not look like a healthy cluster)."""
        return status.get("age_s", 0) + self.feed_age()

    def rate(self, key, get):
        """Per-second change of get(counters) over the last RATE_WINDOW_S,
        from after the last reset (a restarted process counts from 0 again)."""
        h = self.history.get(key)
        if not h or len(h) < 2:
            return None
        try:
            values = [(t, get(c)) for t, c in h]
        except (KeyError, TypeError):
            return None
        t1, v1 = values[-1]
        start = len(values) - 1
        while start > 0 and values[start - 1][1] <= values[start][1] and \
                values[start - 1][0] >= t1 - RATE_WINDOW_S:
            start -= 1
        t0, v0 = values[start]
        if t1 <= t0:
            return None
        return (v1 - v0) / (t1 - t0)

    def rate_sum(self, role, get):
        """The rates of every process of a role, summed (None before any is known)."""
        rates = [r for r in (self.rate(k, get) for k, _ in self.of_role(role)) if r is not None]
        return sum(rates) if rates else None

    def of_role(self, role):
        return sorted((k, s) for k, s in self.statuses.items() if k[0] == role)

    def alerts(self):
        out = []
        if self.feed_error:
            out.append(self.feed_error)
        elif self.snapshots and self.feed_age() > SILENT_AFTER_S:
            out.append("status feed silent for %.1f s" % self.feed_age())
        for key, s in sorted(self.statuses.items()):
            name = "%s:%d" % key
            if self.age(s) > SILENT_AFTER_S:
                out.append("%s silent for %.1f s" % (name, self.age(s)))
            drops = self.rate(key, drop_total)
            if drops and drops > 0:
                out.append("%s dropping: +%.1f/s (now %d)" % (
                    name, drops, drop_total(s.get("counters", {}))))
        for key, s in self.of_role("learner"):
            if s.get("state") not in ("running", "ready"):
                continue
            ups = self.rate(key, lambda c: c["update_step"])
            waits = self.rate(key, lambda c: c["sample_waits"])
            if ups is not None and ups < 1 and waits and waits > 0:
                out.append("learner:%d starving: %.1f updates/s, waiting for samples" % (
                    key[1], ups))
        return out


def fmt(x, spec="%.1f", none="—"):
    return none if x is None else spec % x


def render(m, width=120):
    """The dashboard as lines of at most width characters."""
    L = []

    def line(text=""):
        L.append(text[:width])

    line("mtq monitor  %s  run %s  %s   (q quits)" % (
        m.run_dir or "", m.config.get("run_id", "?"), time.strftime("%H:%M:%S")))
    line()
    line("PROCESSES")
    line("  %-16s %-14s %-8s %-9s %8s %6s" % ("ROLE:ID", "HOST", "PID", "STATE", "HEARTBEAT", "CPU%"))
    for key, s in sorted(m.statuses.items()):
        cpu = m.cpu.get(s.get("pid", 0))
        age = m.age(s)
        flag = "  SILENT" if age > SILENT_AFTER_S else ""
        line("  %-16s %-14s %-8s %-9s %7.1fs %6s%s" % (
            "%s:%d" % key, (s.get("host") or "")[:14], s.get("pid", ""), s.get("state", "?"),
            age, fmt(cpu[2] if cpu else None, "%.0f"), flag))
    if not m.statuses:
        line("  (no status yet: is the cluster up, on this domain?)")

    actors, replays = m.of_role("actor"), m.of_role("replay")
    learners, discs = m.of_role("learner"), m.of_role("discriminator")
    line()
    line("TOPICS (from the processes' counters)")
    sent = m.rate_sum("actor", lambda c: c["transitions_sent"])
    stored = m.rate_sum("replay", lambda c: c["seq_accounting"]["accepted"])
    rejected = sum(s.get("counters", {}).get("seq_accounting", {}).get("rejected", 0)
                   for _, s in replays)
    line("  %-16s writers %d  readers %d  transitions/s sent %s, stored %s  ~MB/s %s  rejected %d" % (
        "mtq/transitions", len(actors), len(replays), fmt(sent), fmt(stored),
        fmt(None if sent is None else sent * TRANSITION_BYTES / 1e6, "%.2f"), rejected))
    line("  %-16s writers %d  readers %d  versions/s %s" % (
        "mtq/policy", len(learners), len(actors),
        fmt(m.rate_sum("learner", lambda c: c["policy_version"]), "%.2f")))
    line("  %-16s writers %d" % ("mtq/status", len(m.statuses)))

    for key, s in learners:
        c = s.get("counters", {})
        r = m.learner_row
        alpha = r.get("alpha") or []
        line()
        line("LEARNER %d  updates/s %s  update %s  policy v%s  sample waits %s/s  gemm %s x%s" % (
            key[1], fmt(c.get("updates_per_s")), c.get("update_step", "?"),
            c.get("policy_version", "?"), fmt(m.rate(key, lambda x: x["sample_waits"])),
            c.get("gemm", "?"), c.get("threads", 1)))
        if r:
            line("  critic loss %s  actor loss %s  mean Q %s  entropy %s  bc %s" % (
                fmt(r.get("critic_loss"), "%.3g"), fmt(r.get("actor_loss"), "%.3g"),
                fmt(r.get("mean_q"), "%.3g"), fmt(r.get("entropy"), "%.3g"),
                fmt(r.get("bc_loss"), "%.3g")))
            if alpha:
                line("  alpha per task " + " ".join("%.2g" % a for a in alpha))

    spi = (m.config.get("replay") or {}).get("samples_per_insert")
    for key, s in replays:
        c = s.get("counters", {})
        ins = m.rate(key, lambda x: x["inserts"])
        smp = m.rate(key, lambda x: x["samples"])
        ratio = c["samples"] / c["inserts"] if c.get("inserts") else None
        line()
        line("REPLAY %d  online %s  demo %s  prior %s  inserts/s %s  samples/s %s" % (
            key[1], c.get("online_size", "?"), c.get("demo_size", 0), c.get("prior_size", 0),
            fmt(ins), fmt(smp, "%.0f")))
        line("  per task %s  sampled/inserted %s (target %s)  insert waits %s/s  actors %s" % (
            c.get("online_size_per_task", []), fmt(ratio), spi if spi is not None else "?",
            fmt(m.rate(key, lambda x: x["insert_waits"])), c.get("actors", "?")))

    if actors:
        line()
        line("ACTORS")
        for key, s in actors:
            c = s.get("counters", {})
            line("  actor:%-4d env steps/s %s  episodes %s  policy v%s  write waits %s/s" % (
                key[1], fmt(m.rate(key, lambda x: x["env_steps"])), c.get("episodes", "?"),
                c.get("policy_version", "?"), fmt(m.rate(key, lambda x: x["write_waits"]))))
    if m.episodes:
        line("  success over each task's last %d episodes (local metrics)" % SUCCESS_EPISODES)
        for task in sorted(m.episodes):
            eps = list(m.episodes[task])
            last = eps[-SUCCESS_EPISODES:]
            rolling = [sum(eps[max(0, i - 9):i + 1]) / len(eps[max(0, i - 9):i + 1])
                       for i in range(max(0, len(eps) - 40), len(eps))]
            line("    %-22s %4.2f  %s" % (task, sum(last) / len(last), sparkline(rolling)))

    for key, s in discs:
        c = s.get("counters", {})
        line()
        line("DISCRIMINATOR %d  %s" % (key[1], " ".join(
            "%s %s" % (k, v) for k, v in sorted(c.items()) if isinstance(v, (int, float)))))

    line()
    alerts = m.alerts()
    line("ALERTS" + ("" if alerts else "  none"))
    for a in alerts:
        line("  ! " + a)
    return L


class StatusFeed:
    """`mtq-status --follow` in the background; the latest snapshots queued."""

    def __init__(self, config, run_dir, interval_ms=1000):
        self.proc = subprocess.Popen(
            [binary("mtq-status"), "--config", config, "--run-dir", os.path.join(run_dir, "tmp"),
             "--follow", "--interval-ms", str(interval_ms), "--log-level", "error"],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        self.queue = collections.deque()
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        for line in self.proc.stdout:
            try:
                rows = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(rows, list):
                self.queue.append(rows)

    def drain(self):
        out = []
        while self.queue:
            out.append(self.queue.popleft())
        return out

    def close(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()


def load_config_json(config):
    """The run config as JSON ({} when mtq-config refuses it: the feed then says why)."""
    p = run_tool("mtq-config", "--config", config, "json", capture=True)
    try:
        return json.loads(p.stdout) if p.returncode == 0 else {}
    except json.JSONDecodeError:
        return {}


def pump(model, feed):
    for rows in feed.drain():
        model.add_snapshot(rows)
    rc = feed.proc.poll()
    if rc is not None and not model.feed_error:
        model.feed_error = "status feed (mtq-status) exited with %d; ages grow from its last line" % rc
    model.read_metrics()


def run_once(config, run_dir, seconds=2.5):
    """One frame to stdout after `seconds` of listening (for scripts)."""
    model = Model(run_dir, load_config_json(config))
    feed = StatusFeed(config, run_dir, interval_ms=500)
    try:
        deadline = time.time() + seconds
        while time.time() < deadline:
            time.sleep(0.1)
            pump(model, feed)
    finally:
        feed.close()
    print("\n".join(render(model, 200)))
    return 0


def run_dashboard(config, run_dir, refresh_s=0.5):
    model = Model(run_dir, load_config_json(config))
    feed = StatusFeed(config, run_dir, interval_ms=500)

    def loop(screen):
        curses.curs_set(0)
        screen.timeout(100)
        next_draw = 0.0
        while True:
            key = screen.getch()
            if key in (ord("q"), ord("Q")):
                return
            now = time.time()
            if key == curses.KEY_RESIZE or now >= next_draw:
                pump(model, feed)
                h, w = screen.getmaxyx()
                screen.erase()
                for y, text in enumerate(render(model, max(1, w - 1))[:h]):
                    try:
                        screen.addstr(y, 0, text)
                    except curses.error:
                        pass  # the last cell of a full screen
                screen.refresh()
                next_draw = now + refresh_s

    try:
        curses.wrapper(loop)
    except KeyboardInterrupt:
        pass
    finally:
        feed.close()
    return 0


def cmd_monitor(args):
    """The dashboard on the current run (or --run-dir), or on any run whose
    config is at hand (--config: from a host that has no run folder of it)."""
    if args.config:
        config = os.path.abspath(args.config)
        run_dir = os.path.abspath(args.run_dir) if args.run_dir else None
        log_dir = run_dir or os.path.join("/tmp", "mtq-monitor-%d" % os.getpid())
    else:
        run_dir = current_run(args.run_dir)
        config = os.path.join(run_dir, "config.pbtxt")
        log_dir = run_dir
        if not os.path.exists(config):
            raise LaunchError("%s has no config.pbtxt; was it started with `mtq up`?" % run_dir)
    if args.once:
        return run_once(config, log_dir, args.seconds)
    return run_dashboard(config, log_dir)
