#include "rl/sac_embedding.h"

#include <cmath>
#include <stdexcept>

#include "core/nn/serialize.h"

namespace mtq::rl {

using mtq::config::SacConfig;

std::vector<float> FixedEmbedding(EmbeddingKind kind, int task, int m) {
  std::vector<float> e(m, 0.f);
  if (kind == SacConfig::SINE) {
    for (int j = 0; j < m; ++j) {
      e[j] = static_cast<float>(std::sin(static_cast<double>(task + 1) * (j + 1)));
    }
  } else {
    e[task] = 1.f;
  }
  return e;
}

std::string EmbeddingName(EmbeddingKind kind) { return SacConfig::Embedding_Name(kind); }

EmbeddingKind ParseEmbeddingName(const std::string& s) {
  EmbeddingKind k;
  if (!SacConfig::Embedding_Parse(s, &k)) throw std::runtime_error("unknown embedding " + s);
  return k;
}

TaskEmbedding::TaskEmbedding(EmbeddingKind kind, int num_tasks) : kind_(kind), m_(num_tasks) {
  if (num_tasks < 1) throw std::invalid_argument("TaskEmbedding: num_tasks < 1");
  table_.resize(m_, m_);
  for (int k = 0; k < m_; ++k) {
    std::vector<float> e = FixedEmbedding(kind, k, m_);
    for (int j = 0; j < m_; ++j) table_(j, k) = e[j];
  }
  if (learned()) {
    params_ = Eigen::Map<nn::Vec>(table_.data(), table_.size());
    grads_ = nn::Vec::Zero(params_.size());
  }
}

void TaskEmbedding::Init(std::mt19937_64& rng) {
  if (learned()) nn::XavierUniform(rng, params_.data(), m_, m_);
}

void TaskEmbedding::Fill(const int32_t* task, int batch, nn::Mat* x, int row0) const {
  const float* base = learned() ? params_.data() : table_.data();
  for (int i = 0; i < batch; ++i) {
    const int k = task[i];
    if (k < 0 || k >= m_) throw std::out_of_range("task id " + std::to_string(k));
    x->col(i).segment(row0, m_) = nn::CVecMap(base + static_cast<size_t>(k) * m_, m_);
  }
}

void TaskEmbedding::Accumulate(const int32_t* task, int batch, const nn::MatRef& d) {
  if (!learned()) return;
  for (int i = 0; i < batch; ++i) {
    nn::VecMap(grads_.data() + static_cast<size_t>(task[i]) * m_, m_) += d.col(i);
  }
}

void TaskEmbedding::Save(nn::NetParams* p, const std::string& prefix) const {
  (*p->mutable_meta())[prefix + "embedding"] = EmbeddingName(kind_);
  (*p->mutable_meta())[prefix + "num_tasks"] = std::to_string(m_);
  if (learned()) nn::PutTensor(p, prefix + "M", {m_, m_}, params_.data());
}

void TaskEmbedding::Load(const nn::NetParams& p, const std::string& prefix) {
  const EmbeddingKind kind = ParseEmbeddingName(nn::GetMeta(p, prefix + "embedding"));
  const int m = std::stoi(nn::GetMeta(p, prefix + "num_tasks"));
  if (kind != kind_ || m != m_) *this = TaskEmbedding(kind, m);
  if (learned()) nn::GetTensor(p, prefix + "M", params_.size(), params_.data());
}

}  // namespace mtq::rl
