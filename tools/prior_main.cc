// mtq-prior: turns the end of an MT-SAC pretraining into the prior of the
// single lives: the replay server's exported buffer plus, per transition, the
// frozen critic's Q1(s, a) min-max normalised over the prior data, and the
// learner checkpoint the single life starts from.
//   mtq-prior --config run.pbtxt --run-dir RUN --dataset RUN/data/online.mtqd --out RUN/prior
//             [--keep-per-task N [--keep uniform|newest]]
// Writes OUT/prior.mtqd and OUT/checkpoint.bin. --keep-per-task keeps N
// transitions of each task (e.g. to ship a prior under ~20 MB): a seeded
// uniform sample of the buffer (default), or its newest N. The newest are the
// final policy's alone, so a task it fails keeps no successes (an earlier
// shipped prior kept 0 of push's 23,247 goal-reaching transitions that way). The Q
// range is that of the kept data, which is the prior the lives see.
#include <filesystem>

#include <spdlog/spdlog.h>

#include "core/process.h"
#include "rl/checkpointer.h"
#include "rl/sac.h"
#include "storage/dataset.h"

int main(int argc, char** argv) {
  std::string dataset, out, checkpoint;
  int64_t keep_per_task = 0;
  std::string keep_rule = "uniform";
  return mtq::RunProcess(
      argc, argv, "prior", "Builds the prior (dataset with prior Q + checkpoint) of a run.",
      [&](mtq::ProcessContext& ctx) {
        namespace fs = std::filesystem;
        if (dataset.empty() || out.empty())
          throw mtq::FlagError("--dataset and --out are required");
        if (keep_rule != "uniform" && keep_rule != "newest")
          throw mtq::FlagError("--keep must be uniform or newest, not '" + keep_rule + "'");
        mtq::ckpt::Checkpoint c;
        if (checkpoint.empty()) {
          mtq::rl::Checkpointer ckpts((fs::path(ctx.run_dir()) / "checkpoints").string(), 1 << 30);
          auto latest = ckpts.LoadLatest(&checkpoint);
          if (!latest) throw std::runtime_error("no checkpoint in " + ctx.run_dir());
          c = *latest;
        } else {
          c = mtq::rl::Checkpointer::Read(checkpoint);
        }
        mtq::rl::MtSac sac(ctx.config().sac(), ctx.config().seed());
        sac.Load(c);
        mtq::storage::Dataset d = mtq::storage::ReadDataset(dataset);
        // Q1 in chunks (the critic's buffers are sized per batch).
        std::vector<float> q(d.data.size), chunk_q;
        const int chunk = 4096;
        for (int i0 = 0; i0 < d.data.size; i0 += chunk) {
          const int n = std::min(chunk, d.data.size - i0);
          mtq::Batch b;
          b.Resize(n);
          std::copy_n(d.data.obs.begin() + static_cast<size_t>(i0) * mtq::kObsDim, n * mtq::kObsDim,
                      b.obs.begin());
          std::copy_n(d.data.action.begin() + static_cast<size_t>(i0) * mtq::kActDim,
                      n * mtq::kActDim, b.action.begin());
          std::copy_n(d.data.task.begin() + i0, n, b.task.begin());
          sac.CriticQ1(b, &chunk_q);
          std::copy(chunk_q.begin(), chunk_q.end(), q.begin() + i0);
        }
        if (keep_per_task > 0) {
          d.data.prior_q = std::move(q);  // the raw Q travels with its items
          const uint64_t seed = ctx.config().seed();
          mtq::Batch kept = keep_rule == "newest"
                                ? mtq::storage::KeepNewestPerTask(d.data, keep_per_task)
                                : mtq::storage::SampleUniformPerTask(d.data, keep_per_task, seed);
          spdlog::info("kept {} {} transitions per task: {} of {}", keep_rule, keep_per_task,
                       kept.size, d.data.size);
          q = std::move(kept.prior_q);
          d.data = std::move(kept);
          d.meta["keep_per_task"] = std::to_string(keep_per_task);
          d.meta["keep_rule"] = keep_rule;
          if (keep_rule == "uniform") d.meta["keep_seed"] = std::to_string(seed);
        }
        mtq::storage::DatasetMeta meta = d.meta;
        d.data.prior_q = mtq::storage::NormalizePriorQ(q, &meta);
        meta["checkpoint_update_step"] = std::to_string(c.update_step());
        meta["source_dataset"] = dataset;
        fs::create_directories(out);
        mtq::storage::WriteDataset((fs::path(out) / "prior.mtqd").string(), d.data, meta);
        mtq::rl::Checkpointer copy(out, 1 << 30);
        const std::string ck = copy.Save(c);
        fs::rename(ck, fs::path(out) / "checkpoint.bin");
        spdlog::info("prior: {} transitions, Q range [{}, {}], checkpoint of update {} -> {}",
                     d.data.size, meta[mtq::storage::kMetaQMin], meta[mtq::storage::kMetaQMax],
                     c.update_step(), out);
        return 0;
      },
      [&](mtq::FlagParser* flags) {
        flags->AddString("dataset", &dataset, "dataset exported by the replay server");
        flags->AddString("out", &out, "output folder");
        flags->AddString("checkpoint", &checkpoint,
                         "learner checkpoint (default: newest of the run)");
        flags->AddInt("keep-per-task", &keep_per_task, "keep N transitions per task (0 = all)");
        flags->AddString("keep", &keep_rule, "which N: uniform (seeded sample) or newest");
      });
}
