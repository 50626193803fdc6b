"""A running cluster grows and shrinks by actors:

  launch/mtq add actor [--host H] [--tasks a,b] [--id N]   another actor, a cluster-unique id
  launch/mtq remove actor:ID                              stops it cleanly

An added actor runs on this host, or on another over ssh (a host the head
started with `up --ssh`, or a new one: it gets the config and a share of its
own). Removing one stops it with SIGTERM: it publishes its partly filled
batch and waits for the replay server to acknowledge what it logged before
it exits.
"""
import os
import re
import shutil

from . import remote
from .cluster import load_state, save_state, status_snapshot
from .errors import LaunchError
from .layout import read_cluster
from .paths import current_run
from .processes import alive, next_participant_id, start_process, stop_pids
from .security import issue_for_run

STOP_TIMEOUT_S = 30  # the actor's drain waits up to 10 s for acknowledgements


def free_actor_id(run_dir, state):
    """One above every actor id the cluster knows: the layout's, this host's,
    every host's on mtq/status, and those added before."""
    ids = {p["id"] for p in read_cluster(state["config"])["process"] if p["role"] == "actor"}
    ids |= {p["id"] for p in state["processes"] if p["role"] == "actor"}
    ids |= {a["id"] for a in state.get("added", [])}
    ids |= {s["id"] for s in status_snapshot(run_dir, wait_ms=1500) if s["role"] == "actor"}
    return max(ids) + 1 if ids else 0


def config_with_entry(run_dir, actor_id, host, tasks):
    """The run's config with a layout entry for the new actor (its tasks):
    what that actor reads; the others keep reading config.pbtxt."""
    with open(os.path.join(run_dir, "config.pbtxt")) as f:
        text = f.read()
    entry = 'process { role: "actor" id: %d host: "%s"%s }\n' % (
        actor_id, host, "".join(' tasks: "%s"' % t for t in tasks))
    text, n = re.subn(r"\bcluster\s*\{", lambda m: m.group(0) + "\n  " + entry, text, count=1)
    if n == 0:
        text += "cluster {\n  " + entry + "}\n"
    path = os.path.join(run_dir, "actor-%d.pbtxt" % actor_id)
    with open(path, "w") as f:
        f.write(text)
    return path


def add_here(run_dir, state, actor_id, tasks, log_level):
    host = state.get("host") or "localhost"
    entry = {"role": "actor", "id": actor_id, "host": host, "binary": "mtq-actor",
             "participant_id": next_participant_id(state), "added": True}
    if tasks:
        entry["config"] = config_with_entry(run_dir, actor_id, host, tasks)
    issue_for_run(run_dir, "actor-%d" % actor_id)
    entry["pid"] = start_process(run_dir, entry, log_level)
    state["processes"].append(entry)
    save_state(run_dir, state)
    print("mtq: added actor:%d on %s as pid %d" % (actor_id, host, entry["pid"]))


def new_share(run_dir, config, host):
    """A host of no share yet (`add --host NEW`): its own state, the config copied."""
    os.makedirs(os.path.join(run_dir, "logs"), exist_ok=True)
    shutil.copyfile(config, os.path.join(run_dir, "config.pbtxt"))  # as `up` does
    state = {"run_dir": run_dir, "config": config, "host": host, "cluster_size": 0,
             "processes": [], "remote": []}
    save_state(run_dir, state)
    return state


def cmd_add(args):
    if args.role != "actor":
        raise LaunchError("only actors can be added to a running cluster (not %s)" % args.role, 2)
    run_dir = os.path.abspath(args.run_dir) if args.run_dir else None
    if run_dir is None or os.path.exists(os.path.join(run_dir, "cluster.json")):
        run_dir = current_run(args.run_dir)
        state = load_state(run_dir)
    elif args.config:
        state = new_share(run_dir, os.path.abspath(args.config), args.host or "localhost")
    else:
        raise LaunchError("%s has no cluster.json (a new host's share needs --config)" % run_dir)
    tasks = [t for t in (args.tasks or "").split(",") if t]
    actor_id = args.id if args.id is not None else free_actor_id(run_dir, state)
    here = state.get("host") or "localhost"
    host = args.host or here
    if host == here:
        add_here(run_dir, state, actor_id, tasks, args.log_level)
        return 0
    # Another host: its launcher starts the actor (a new host gets a share first).
    hosts = [r["host"] for r in state.get("remote", [])]
    argv = ["add", "actor", "--host", host, "--id", str(actor_id), "--log-level", args.log_level]
    if tasks:
        argv += ["--tasks", ",".join(tasks)]
    if host not in hosts:
        remote_config = os.path.join(run_dir, "cluster-config.pbtxt")
        with open(state["config"]) as f:
            rc, out = remote.run_on(host, "mkdir -p %s && cat > %s" % (run_dir, remote_config),
                                    stdin=f.read())
        if rc != 0:
            raise LaunchError("cannot reach %s over ssh: %s" % (host, out))
        argv += ["--config", remote_config]
        state.setdefault("remote", []).append({"host": host, "run_dir": run_dir})
    state.setdefault("added", []).append({"role": "actor", "id": actor_id, "host": host})
    save_state(run_dir, state)
    print(remote.on_host(host, run_dir, argv))
    return 0


def cmd_remove(args):
    role, _, ident = args.target.partition(":")
    if role != "actor" or not ident.isdigit():
        raise LaunchError("remove takes actor:ID (not %s)" % args.target, 2)
    actor_id = int(ident)
    run_dir = current_run(args.run_dir)
    state = load_state(run_dir)
    mine = [p for p in state["processes"] if p["role"] == "actor" and p["id"] == actor_id]
    if mine:
        p = mine[0]
        p["stopped"] = True  # a supervisor must not take it for a crash
        save_state(run_dir, state)
        stop_pids([p["pid"]], timeout=STOP_TIMEOUT_S)
        if alive(p["pid"]):
            raise LaunchError("actor:%d (pid %d) did not stop" % (actor_id, p["pid"]))
        state["processes"].remove(p)
        save_state(run_dir, state)
        print("mtq: removed actor:%d (its logged batches were acknowledged or stay in its "
              "log: %s/logs/actor-%d.log)" % (actor_id, run_dir, actor_id))
        return 0
    where = [a["host"] for a in state.get("added", []) if a["id"] == actor_id]
    where += [p.get("host") for p in read_cluster(state["config"])["process"]
              if p["role"] == "actor" and p["id"] == actor_id]
    for r in state.get("remote", []):
        if r["host"] in where:
            print(remote.on_host(r["host"], r["run_dir"], ["remove", args.target]))
            state["added"] = [a for a in state.get("added", []) if a["id"] != actor_id]
            save_state(run_dir, state)
            return 0
    raise LaunchError("no actor:%d in %s or on the hosts it started" % (actor_id, run_dir))
