#include "bench/drift_bench.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "bench/synthetic_batches.h"
#include "core/nn/gemm.h"
#include "idl/checkpoint.pb.h"
#include "rl/sac.h"

namespace mtq::bench {
namespace {

// Every parameter of every module (actor, critics, targets, alpha,
// embeddings), Adam's moments left out, in one vector.
std::vector<float> Parameters(const rl::MtSac& sac) {
  ckpt::Checkpoint c;
  sac.Save(&c);
  std::vector<float> out;
  for (const auto& m : c.module()) {
    for (const auto& t : m.params().tensor()) {
      const size_t n = t.data().size() / sizeof(float);
      const size_t at = out.size();
      out.resize(at + n);
      std::memcpy(out.data() + at, t.data().data(), n * sizeof(float));
    }
  }
  return out;
}

double RelativeL2(const std::vector<float>& x, const std::vector<float>& ref) {
  double d = 0, r = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    d += (double{x[i]} - ref[i]) * (double{x[i]} - ref[i]);
    r += double{ref[i]} * ref[i];
  }
  return std::sqrt(d / std::max(r, 1e-300));
}

double RelativeAbs(double x, double ref) {
  return std::fabs(x - ref) / std::max(std::fabs(ref), 1e-12);
}

// One learner per backend, from one seed, each on the same batches; the
// backend is switched around each learner's update (one thread).
struct Learner {
  nn::GemmBackend backend;
  rl::MtSac sac;
  rl::UpdateStats stats;
};

}  // namespace

int Drift(const DriftOptions& o, const std::string& cmdline) {
  config::SacConfig cfg;
  cfg.set_batch_size(o.batch);
  cfg.set_num_tasks(o.tasks);
  cfg.set_version(config::SacConfig::V2);
  cfg.set_embedding(rl::ParseEmbeddingName("SINE"));
  std::vector<Learner> learners;
  for (const nn::GemmBackend b :
       {nn::GemmBackend::kEigen, nn::GemmBackend::kOneDnnBf16, nn::GemmBackend::kOpenBlas}) {
    if (!nn::GemmAvailable(b)) {
      std::fprintf(stderr, "mtq-bench drift: %s does not run here: %s\n", nn::GemmBackendName(b),
                   nn::GemmUnavailableWhy(b).c_str());
      return 2;
    }
    learners.push_back({b, rl::MtSac(cfg, 0), {}});
  }
  SyntheticBatches data(20000, o.tasks, 0);
  Batch batch;
  const int last = *std::max_element(o.at.begin(), o.at.end());
  for (int u = 1; u <= last; ++u) {
    data.Next(o.batch, &batch);
    for (Learner& l : learners) {
      nn::SetGemmBackend(l.backend);
      l.stats = l.sac.UpdateInPlace(batch);
    }
    if (std::find(o.at.begin(), o.at.end(), u) == o.at.end()) continue;
    const std::vector<float> ref = Parameters(learners[0].sac);
    const rl::UpdateStats& f = learners[0].stats;
    for (size_t i = 1; i < learners.size(); ++i) {
      const rl::UpdateStats& s = learners[i].stats;
      const double params = RelativeL2(Parameters(learners[i].sac), ref);
      const double critic = RelativeAbs(s.critic_loss, f.critic_loss);
      const double actor = RelativeAbs(s.actor_loss, f.actor_loss);
      const char* name = nn::GemmBackendName(learners[i].backend);
      if (o.json) {
        std::printf(
            "{\"bench\": \"drift\", \"against\": \"eigen\", \"backend\": \"%s\", \"precision\": "
            "\"%s\", \"batch\": %d, \"updates\": %d, \"params_rel_l2\": %.3e, "
            "\"critic_loss_rel\": %.3e, \"actor_loss_rel\": %.3e, \"critic_loss\": %.6g, "
            "\"critic_loss_fp32\": %.6g, \"cmd\": \"%s\"}\n",
            name, nn::GemmPrecision(learners[i].backend), o.batch, u, params, critic, actor,
            s.critic_loss, f.critic_loss, cmdline.c_str());
      } else {
        std::printf(
            "after %5d updates, %-12s vs eigen: parameters %.2e, critic loss %.2e, "
            "actor loss %.2e (relative)\n",
            u, name, params, critic, actor);
      }
    }
  }
  nn::SetGemmBackend(nn::GemmBackend::kEigen);
  return 0;
}

}  // namespace mtq::bench
