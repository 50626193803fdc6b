"""mtq: the one launcher of mtqwale.

  launch/mtq test                         build and run the test suite (ctest)
  launch/mtq demo [--run-dir DIR]         short MT-SAC pretraining on 7 tasks + prior export
  launch/mtq up CONFIG [--run-dir DIR] [--detach] [--host NAME] [--ssh]
                                          start the cluster's processes (--host: only those
                                          whose `host` is NAME; run it on each machine;
                                          --ssh: this machine starts the others over ssh)
  launch/mtq hosts CONFIG                 the cluster's hosts, their processes and commands
  launch/mtq down [--run-dir DIR]         stop them cleanly (SIGTERM, then SIGKILL)
  launch/mtq status [--run-dir DIR] [--json]
  launch/mtq restart ROLE[:ID] [--run-dir DIR]
  launch/mtq add actor [--host H] [--tasks T,..]  another actor in the running cluster
  launch/mtq remove actor:ID              stop one actor cleanly
  launch/mtq monitor [--run-dir DIR | --config C] [--once]
                                          live dashboard: processes, topics, learner,
                                          replay, actors, alerts (q quits)
  launch/mtq single-life CONFIG [--run-dir DIR] [--distributed] [--jobs N] [--lives FILE]
  launch/mtq hard-lives [CONFIG] --run-dir RUN [--prior-dir P] [--jobs N]
                                          screen a prior for the lives it fails, run every
                                          method on them, report (resumable, sharded)
  launch/mtq single-life ... --slurm N    the lives as a Slurm job array of N shards
  launch/mtq lives-status RUN             rows per shard; the Slurm array's tasks
  launch/mtq merge-lives DEST RUN...      rows of other runs into DEST, each life once
  launch/mtq report RUN_DIR
  launch/mtq pipeline --run-dir RUN      pretrain -> prior -> single lives -> report (resumable)
  launch/mtq protocol status|run|collect|report [--protocol FILE]
                                          the staged single-life protocol
                                          (deploy/protocols/single-life.yaml): what remains,
                                          its next leg, its rows, its report
  launch/mtq security init|issue|list DIR DDS Security: CAs, governance, one identity per
                                          process (dds.security; docs/security.md);
                                          secrets DIR: them as Kubernetes Secrets

The run folder holds config.pbtxt (the copy every process reads), cluster.json
(pids), logs/, metrics/, checkpoints/, data/. `runs/current` points at the
latest run so that down/status/restart need no --run-dir.
"""
import argparse
import os
import sys

from .cluster import cmd_down, cmd_hosts, cmd_restart, cmd_status, cmd_topic, cmd_up
from .demo import LIFE_TASKS, cmd_demo
from .errors import LaunchError
from .lives import cmd_hard_lives, cmd_merge_lives, cmd_report, cmd_single_life
from .monitor import cmd_monitor
from .paths import ROOT
from .pipeline import cmd_pipeline
from .protocol import cmd_protocol
from .scaling import cmd_add, cmd_remove
from .security import cmd_security
from .slurm import cmd_lives_status
from .suite import cmd_test

# Each returns its exit status (None: 0) or raises LaunchError.
COMMANDS = {"single-life": cmd_single_life, "hard-lives": cmd_hard_lives,
            "merge-lives": cmd_merge_lives, "lives-status": cmd_lives_status, "report": cmd_report,
            "pipeline": cmd_pipeline, "protocol": cmd_protocol,
            "up": cmd_up, "hosts": cmd_hosts, "down": cmd_down, "status": cmd_status,
            "restart": cmd_restart, "topic": cmd_topic, "test": cmd_test, "demo": cmd_demo,
            "monitor": cmd_monitor, "security": cmd_security, "add": cmd_add,
            "remove": cmd_remove}


def lives_at_scale(p, slurm_help):
    """The options of the commands that run many lockstep lives: every core,
    a Slurm job array, the report after."""
    p.add_argument("-j", "--jobs", type=int, default=0,
                   help="lockstep lives in parallel, one process per core (default: every core)")
    p.add_argument("--slurm", type=int, metavar="N", help=slurm_help)
    p.add_argument("--slurm-parallel", type=int, default=0, metavar="K",
                   help="with --slurm: at most K array tasks at once")
    p.add_argument("--no-report", action="store_true")
    p.add_argument("--log-level", default="info")


def parser():
    ap = argparse.ArgumentParser(prog="mtq", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("up")
    p.add_argument("config")
    p.add_argument("--run-dir")
    p.add_argument("--detach", action="store_true", help="return once all processes are ready")
    p.add_argument("--ready-timeout", type=float, default=60)
    p.add_argument("--log-level", default="info")
    p.add_argument("--host", help="start only the processes whose host is NAME (with --ssh: "
                                  "this machine's name in the layout, default localhost)")
    p.add_argument("--ssh", action="store_true",
                   help="also start every other host's processes, over ssh ($MTQ_SSH), with "
                        "that host's launcher; down and restart on this host then reach them")
    p.add_argument("--insecure", action="store_true",
                   help="DDS Security off: any user of this host can read and stop the run "
                   "(default: the run's own CA, docs/security.md)")
    p = sub.add_parser("hosts")
    p.add_argument("config")
    p = sub.add_parser("down")
    p.add_argument("--run-dir")
    p = sub.add_parser("status")
    p.add_argument("--run-dir")
    p.add_argument("--json", action="store_true")
    p.add_argument("--wait-ms", type=int, default=5000)
    p = sub.add_parser("topic", help="list, echo, hz or bw of the run's DDS topics (mtq-topic)")
    p.add_argument("verb", choices=["list", "info", "echo", "hz", "bw"])
    p.add_argument("topic", nargs="?", help="e.g. mtq/transitions (all verbs but list)")
    p.add_argument("--run-dir")
    p.add_argument("--seconds", type=int, default=0, help="stop after N s (0: until Ctrl-C)")
    p.add_argument("--window", type=int, default=100, help="samples per hz/bw estimate")
    p.add_argument("--json", action="store_true", help="JSON for scripts")
    p.add_argument("--field", help="echo: print only this field of each sample")
    p.add_argument("--config", help="a run's config, where this host has no run folder of it")
    p = sub.add_parser("monitor", help="live dashboard of the run (q quits)")
    p.add_argument("--run-dir")
    p.add_argument("--config", help="a run's config, where this host has no run folder of it")
    p.add_argument("--once", action="store_true", help="print one frame after --seconds and exit")
    p.add_argument("--seconds", type=float, default=2.5)
    p = sub.add_parser("restart")
    p.add_argument("target", help="role or role:id")
    p.add_argument("--run-dir")
    p.add_argument("--log-level", default="info")
    p = sub.add_parser("add", help="another actor in the running cluster (cluster-unique id)")
    p.add_argument("role", choices=["actor"])
    p.add_argument("--host", help="where (default: this host; another: over ssh)")
    p.add_argument("--tasks", help="comma-separated task subset (default: env.tasks)")
    p.add_argument("--id", type=int, help="the id (default: one above every actor id known)")
    p.add_argument("--config", help="a new host's share: the run config")
    p.add_argument("--run-dir")
    p.add_argument("--log-level", default="info")
    p = sub.add_parser("remove", help="stop one actor cleanly (its logged batches acknowledged)")
    p.add_argument("target", help="actor:ID")
    p.add_argument("--run-dir")
    p = sub.add_parser("demo")
    p.add_argument("--config", default=os.path.join(ROOT, "deploy", "configs", "demo.pbtxt"))
    p.add_argument("--run-dir")
    p.add_argument("--episodes", type=int, default=3)
    p.add_argument("--timeout", type=float, default=1800)
    p.add_argument("--keep-per-task", type=int, default=0,
                   help="the prior keeps a uniform sample of N transitions per task (0 = all)")
    p.add_argument("--life-tasks", default=LIFE_TASKS,
                   help="after the pretraining, the first hard life of each of these tasks from "
                   "the shipped prior")
    p.add_argument("--life-steps", type=int, default=10000,
                   help="each single life's step limit per method (0 = no single lives)")
    p.add_argument("--log-level", default="info")
    p.add_argument("--insecure", action="store_true",
                   help="DDS Security off: any user of this host can read and stop the run "
                   "(default: the run's own CA, docs/security.md)")
    p = sub.add_parser("test")
    p.add_argument("-j", "--jobs", type=int, default=1)
    p.add_argument("-R", "--filter")
    p = sub.add_parser("single-life")
    p.add_argument("config", nargs="?",
                   default=os.path.join(ROOT, "deploy", "configs", "single_life.pbtxt"))
    p.add_argument("--run-dir")
    p.add_argument("--masking", default="both", choices=["both", "on", "off"])
    p.add_argument("--tasks", help="comma-separated (default: the config's / the seven)")
    p.add_argument("--trials", type=int)
    p.add_argument("--max-steps", type=int)
    p.add_argument("--methods", help="comma-separated: mt-qwale,mt-sac-finetune,mt-sac-frozen,"
                   "qwale-single-task,mt-qwale-env-reward,mt-qwale-uniform-weights")
    p.add_argument("--prior-dir")
    p.add_argument("--novelty", help="what is new in the life's world: layout (default, the "
                   "seed's), gravity-0.5, gravity-1.5, wind, friction-0.3, mass-3 (any strength: "
                   "gravity-X, wind-X newtons, friction-X, mass-X), or layout+NAME")
    p.add_argument("--distributed", action="store_true",
                   help="asynchronous: each life a DDS cluster of real processes")
    p.add_argument("--insecure", action="store_true",
                   help="DDS Security off: any user of this host can read and stop each life's cluster "
                   "(default: each life's cluster's own CA, docs/security.md)")
    p.add_argument("--life-timeout", type=float, default=7200)
    p.add_argument("--lives", help="the lives of this hard-life file instead of the grid")
    p.add_argument("--per-task", type=int, help="with --lives: the first N lives of each task")
    p.add_argument("--shard", help="I/N: only every N-th life from the I-th")
    lives_at_scale(p, "submit the lives as a Slurm job array of N shards and return")
    p = sub.add_parser("hard-lives", help="screen a prior for the lives it fails, then run "
                       "every method on them (resumable)")
    p.add_argument("config", nargs="?",
                   default=os.path.join(ROOT, "deploy", "configs", "hard_lives.pbtxt"))
    p.add_argument("--run-dir", required=True)
    p.add_argument("--prior-dir", default=os.path.join(ROOT, "deploy", "prior"))
    p.add_argument("--hard-lives", help="the hard-life file (default PRIOR_DIR/hard_lives.jsonl)")
    p.add_argument("--trials", type=int, help="candidates per task (default: the config's)")
    p.add_argument("--max-steps", type=int, help="the life's budget (default: the config's)")
    p.add_argument("--masking", default="off", choices=["both", "on", "off"])
    p.add_argument("--tasks")
    p.add_argument("--methods")
    p.add_argument("--per-task", type=int, help="the first N hard lives of each task")
    p.add_argument("--rescreen", action="store_true", help="screen even if the file exists")
    p.add_argument("--disc-only", action="store_true",
                   help="MT-QWALE on the discriminator's reward alone (the goal-hidden variant "
                   "that leaves out the env reward, and the goal it encodes)")
    p.add_argument("--screen-only", action="store_true")
    lives_at_scale(p, "submit the screen and the lives as Slurm job arrays of N shards")
    p = sub.add_parser("lives-status", help="rows per shard; a Slurm array's tasks")
    p.add_argument("run_dir")
    p = sub.add_parser("merge-lives", help="rows of other runs into DEST, each life once")
    p.add_argument("dest")
    p.add_argument("sources", nargs="+")
    p = sub.add_parser("report")
    p.add_argument("run_dir")
    p.add_argument("--follow", type=float, metavar="SECONDS",
                   help="redraw the figures every SECONDS while the run goes on (Ctrl-C stops)")
    p = sub.add_parser("protocol", help="the staged single-life protocol: status, run, collect, "
                       "report (deploy/protocols/single-life.yaml)")
    p.add_argument("action", choices=["status", "run", "collect", "report"])
    p.add_argument("--protocol", help="the protocol file (default deploy/protocols/single-life.yaml)")
    p.add_argument("--jobs", type=int, help="run: lives at once (default the file's jobs)")
    p.add_argument("--one-leg", action="store_true", help="run: stop after one leg")
    p = sub.add_parser("pipeline", help="pretrain -> prior -> single lives -> report (resumable)")
    p.add_argument("--run-dir", required=True)
    p.add_argument("--pretrain-config",
                   default=os.path.join(ROOT, "deploy", "configs", "pretrain_long.pbtxt"))
    p.add_argument("--config", default=os.path.join(ROOT, "deploy", "configs", "single_life.pbtxt"))
    p.add_argument("--masking", default="both", choices=["both", "on", "off"])
    p.add_argument("--tasks")
    p.add_argument("--trials", type=int)
    p.add_argument("--max-steps", type=int)
    p.add_argument("--methods")
    p.add_argument("--timeout", type=float, default=7200)
    p.add_argument("--prior-keep-per-task", type=int, default=7500,
                   help="the prior's uniform sample per task, as the shipped prior's (0 = all)")
    p.add_argument("--distributed", action="store_true", help="lives as DDS clusters (asynchronous)")
    p.add_argument("--life-timeout", type=float, default=7200)
    p.add_argument("--log-level", default="info")
    p.add_argument("--insecure", action="store_true",
                   help="DDS Security off: any user of this host can read and stop the run "
                   "(default: the run's own CA, docs/security.md)")
    p = sub.add_parser("security", help="DDS Security files: init DIR, issue DIR ROLE:ID, "
                       "revoke DIR ROLE:ID, list DIR, secrets DIR (Kubernetes Secrets)")
    p.add_argument("action", choices=["init", "issue", "revoke", "list", "secrets"])
    p.add_argument("dir")
    p.add_argument("identity", nargs="*", metavar="ROLE:ID",
                   help="identities to issue (init: besides the config's, monitor and operator)")
    p.add_argument("--config", help="init: an identity for every process of its cluster layout")
    p.add_argument("--life", action="store_true",
                   help="the actors named are single lives' (they may publish mtq/life_transitions)")
    p.add_argument("--bench", action="store_true",
                   help="init: a benchmark's own CA (bench identities; no run may use it)")
    p.add_argument("--days", type=int, default=365, help="how long the certificates hold")
    p.add_argument("--not-before", help="issue: start of validity (UTC, YYYY-MM-DD[THH:MM:SS])")
    p.add_argument("--not-after", help="issue: end of validity (UTC)")
    p.add_argument("--ca-dir", help="where the CAs' private keys and database are (default: DIR; "
                   "a run's own CA: RUN.ca)")
    return ap


def error_lines(e):
    """The `mtq: error:` lines of e. Each error used to be printed where it
    happened, so one raised while another unwound (a `down` in a finally that
    fails too) follows it: the chain of errors, oldest first."""
    msgs = []
    while e is not None:
        if isinstance(e, LaunchError) and e.msg is not None:
            msgs.append("mtq: error: " + e.msg)
        e = e.__context__
    return msgs[::-1]


def main(argv=None):
    """Runs the command of argv (sys.argv[1:] when None) and exits with its status."""
    # Line by line even into a pipe (tee, nohup, CI): the children write at
    # once, and the launcher's own lines must not come after theirs.
    sys.stdout.reconfigure(line_buffering=True)
    args = parser().parse_args(argv)
    try:
        rc = COMMANDS[args.cmd](args)
    except LaunchError as e:
        for line in error_lines(e):
            print(line, file=sys.stderr)
        sys.exit(e.code)
    sys.exit(rc)
