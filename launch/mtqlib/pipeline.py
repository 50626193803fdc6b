"""The whole protocol in one command, resumable: pretraining (the demo's
cluster) -> prior -> single lives -> report. Its own module: it runs both the
demo and the lives, which do not import each other's commands back."""
import os

from .demo import demo
from .lives import single_life


def cmd_pipeline(args):
    """The whole protocol, resumable: pretrain -> prior -> single lives -> report.

    RUN/pretrain is an ordinary demo run (a restart resumes the learner from its
    checkpoint and the replay server from its WAL); RUN/lives skips the lives
    already in results/lives.jsonl.
    """
    run_dir = os.path.abspath(args.run_dir)
    pre = os.path.join(run_dir, "pretrain")
    prior = os.path.join(pre, "prior")
    if os.path.exists(os.path.join(prior, "checkpoint.bin")):
        print("mtq: protocol: prior exists in %s; skipping pretraining" % prior)
    else:
        print("mtq: protocol: pretraining (%s)" % args.pretrain_config)
        # Trimmed as the shipped prior is: lockstep keeps an even share of
        # single_life.prior_transitions (the newest of each task, so a large
        # prior loses its older good states) and the distributed mode all of it.
        demo(args.pretrain_config, pre, episodes=5, timeout=args.timeout,
             log_level=args.log_level, keep_per_task=args.prior_keep_per_task, life_steps=0,
             insecure=args.insecure)
    print("mtq: protocol: single lives")
    return single_life(
        args.config, os.path.join(run_dir, "lives"), masking=args.masking, tasks=args.tasks,
        trials=args.trials, max_steps=args.max_steps, methods=args.methods, prior_dir=prior,
        log_level=args.log_level, distributed=args.distributed, life_timeout=args.life_timeout,
        insecure=args.insecure)
