"""launch/report.py RUN_DIR [--follow SECONDS] (`launch/mtq report`): figures and a summary table of a single-life run.
launch/report.py --novelties OUT_DIR RUN_DIR...: one table and figure across runs of
different novelties (launch/mtq single-life --novelty; bench/novelty_lives.sh).

Reads only run files: RUN_DIR/results/lives*.jsonl (one line per life, written
by mtq-single-life) and, when present, RUN_DIR/metrics/learner-*.jsonl and
actor-*.jsonl (pretraining curves). Writes RUN_DIR/report/:
  success_rate.png        success rate per task x method x masking
  steps_to_success.png    steps to success per task and method (median, IQR, points)
  survival.png            fraction of lives succeeded against steps, per method
                          and masking, with each method's success and its interval
  trajectories_<m>.png    end-effector paths, MT-SAC fine-tune vs MT-QWALE, top (x-y)
                          and side (x-z) view, per task, for masking m = off / on
  learning_curves.png     the learner's critic loss and mean Q, the actors' success
                          (only when metrics exist; a run without
                          lives gets these two alone: `launch/mtq report RUN --follow`)
  pretraining_curves.png  return and success per task against learner updates (the
                          actors' evaluation episodes, held ones too; only when metrics
                          exist)
  summary.md              success / steps per task x method x masking; statistics:
                          Wilson intervals, MT-QWALE against fine-tune paired
                          (McNemar, step ratios, Wilcoxon), bootstrap intervals
  index.html              the tables and every figure above on one page (a file: no
                          server, no external resources, images by relative path)
--follow SECONDS remakes all of it every SECONDS until SIGINT or SIGTERM (exit 0);
the page then reloads itself every SECONDS.
With --novelties, OUT_DIR/:
  novelty_success.png     success rate per novelty and method
  novelty_summary.md      per novelty: success per method, the lives the frozen prior
                          fails and how many of them each learner wins, mean steps;
                          then success per task
Nothing is typed in by hand: every number comes from the files.

rows.py reads the run, figures.py draws, tables.py writes the Markdown, page.py the page.
"""
import glob
import os
import signal
import sys
import time
import traceback

from .. import lifestats
from .figures import (CAPTIONS, learning_curves_figure, novelty_figure, pretraining_curves_figure,
                      steps_figure, success_rate_figure, survival_figure, trajectory_caption,
                      trajectory_figure)
from .page import write_page
from .rows import by_novelty, groups, hard_set, load_lives
from .tables import novelty_summary, screen_section, statistics_section, summary, takeaway


def novelties_main(out, runs):
    lives = by_novelty(runs)
    if not lives:
        sys.exit("no lives in " + ", ".join(runs))
    os.makedirs(out, exist_ok=True)
    novelties, methods, text = novelty_summary(lives)
    novelty_figure(lives, novelties, methods, os.path.join(out, "novelty_success.png"))
    with open(os.path.join(out, "novelty_summary.md"), "w") as f:
        f.write(text)
    print(text)
    print(f"report: {out}/novelty_summary.md, novelty_success.png")


def make_report(run, refresh=None):
    """The report of RUN into RUN/report/ (figures, summary.md, index.html);
    sys.exit with a message when there is nothing to draw."""
    lives = load_lives(run)
    hard = hard_set(run)
    screened = ""
    if hard is not None:
        # The tables are of the hard lives alone; the screen's other rows are its own table.
        lives = [r for r in lives if lifestats.life_of(r) in hard[1]]
        # The lives run so far: those a learner has a row of (the frozen prior
        # has every hard life's from the screen, and fails each by construction).
        # Lives every learner of the run has finished: a pair half run is left out,
        # so that every method's figures are over the same lives.
        learners = {r["method"] for r in lives if r["method"] != "mt-sac-frozen"}
        by_life = {}
        for r in lives:
            by_life.setdefault(lifestats.life_of(r), set()).add(r["method"])
        ran = {k for k, ms in by_life.items() if learners and learners <= ms}
        screened = screen_section(hard[0], lives) + (
            f"Lives of the hard set that every learner ({', '.join(sorted(learners)) or 'none'}) "
            f"has run so far: {len(ran)} of {len(hard[1])}; every other table of this page is "
            "of those.\n\n")
        if ran:
            lives = [r for r in lives if lifestats.life_of(r) in ran]
    out = os.path.join(run, "report")

    def curves():
        made = []
        if learning_curves_figure(run, os.path.join(out, "learning_curves.png")):
            made.append(("learning_curves.png", CAPTIONS["learning_curves.png"]))
        if pretraining_curves_figure(run, os.path.join(out, "pretraining_curves.png")):
            made.append(("pretraining_curves.png", CAPTIONS["pretraining_curves.png"]))
        return made

    if not lives:
        # A training run (no single lives yet): its curves alone.
        if not glob.glob(os.path.join(run, "metrics", "*.jsonl")):
            sys.exit(f"no lives in {run}/results/lives.jsonl and no metrics in {run}/metrics")
        os.makedirs(out, exist_ok=True)
        write_page(run, out, [("pretraining", "Pretraining", None, curves())], refresh,
                   ["No single lives yet: the pretraining curves alone."])
        print(f"report: {out} (curves only: no lives yet)")
        return out
    os.makedirs(out, exist_ok=True)
    success_rate_figure(lives, os.path.join(out, "success_rate.png"))
    steps_figure(lives, os.path.join(out, "steps_to_success.png"))
    survival_figure(lives, os.path.join(out, "survival.png"))
    paths = [(f"trajectories_{k}.png", trajectory_caption(k)) for k in groups(lives)[2]
             if trajectory_figure(lives, k, os.path.join(out, f"trajectories_{k}.png"))]
    pretraining = curves()
    summary_md, statistics_md = summary(lives, run), statistics_section(lives)
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write(summary_md + "\n" + screened + statistics_md)
    write_page(run, out, [
        ("takeaway", "What this run shows", takeaway(run, lives),
         [("survival.png", CAPTIONS["survival.png"])]),
        ("summary", "Single-life summary", summary_md,
         [(f, CAPTIONS[f]) for f in ("success_rate.png", "steps_to_success.png")]),
        ("screen", "The screen", screened, []),
        ("statistics", "Statistics", statistics_md, []),  # survival.png leads the page
        ("paths", "End-effector paths", None, paths),
        ("pretraining", "Pretraining", None, pretraining)], refresh)
    print(f"report: {out}")
    for name in sorted(os.listdir(out)):
        print("  " + name)
    return out


class Stop(BaseException):
    """A second SIGINT or SIGTERM while a report is being made: stop at once."""


def follow(run, period):
    """make_report every `period` seconds until SIGINT or SIGTERM; 0 then. A
    report that fails (nothing to draw yet, a file being written) is said and
    tried again at the next period; the page says so meanwhile."""
    signals = []

    def on_signal(signum, frame):
        signals.append(signum)
        if len(signals) > 1:
            raise Stop()
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, on_signal)
    try:
        while not signals:
            try:
                make_report(run, refresh=period)
                status = "made"
            except SystemExit as e:  # sys.exit(message): nothing to draw yet
                status = f"not made: {e.code}"
                print(f"report: {e.code}", file=sys.stderr, flush=True)
                nothing_yet(run, period, str(e.code))
            except Exception as e:  # noqa: BLE001 - a run folder mid-write; try again
                traceback.print_exc()
                status = f"not made: {type(e).__name__}: {e}"
                nothing_yet(run, period, status)
            print(f"report: {time.strftime('%H:%M:%S')} {status}; next in {period:g} s "
                  "(Ctrl-C or SIGTERM stops)", flush=True)
            deadline = time.monotonic() + period
            while not signals and time.monotonic() < deadline:
                time.sleep(min(0.1, max(0.0, deadline - time.monotonic())))
    except Stop:
        pass
    print(f"report: stopped ({signal.Signals(signals[0]).name})", flush=True)
    return 0


def nothing_yet(run, period, why):
    """A page that says why there is no report yet and reloads (a run just started)."""
    if not os.path.isdir(run):
        return
    out = os.path.join(run, "report")
    os.makedirs(out, exist_ok=True)
    write_page(run, out, [], period, [f"No report yet: {why}"])


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if len(argv) >= 3 and argv[0] == "--novelties":
        return novelties_main(argv[1], argv[2:])
    period = None
    if "--follow" in argv:
        i = argv.index("--follow")
        try:
            period = float(argv[i + 1])
        except (IndexError, ValueError):
            sys.exit("report: --follow SECONDS: a number of seconds")
        if not period > 0:
            print("report: --follow: seconds must be > 0", file=sys.stderr)
            sys.exit(2)
        del argv[i:i + 2]
    if len(argv) != 1 or argv[0].startswith("-"):
        sys.exit(__doc__)
    if period is not None:
        sys.exit(follow(argv[0], period))
    make_report(argv[0])
