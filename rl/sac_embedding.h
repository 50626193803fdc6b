// Task embeddings for the multi-task SAC networks. Task k is 0-based; m = number
// of tasks = embedding width.
//   SINE:    [sin((k+1)*1), ..., sin((k+1)*m)]   (the seed's best)
//   ONE_HOT: e_k
//   LEARNED: M e_k (column k of an m x m matrix M, Xavier-initialised and
//            trained by backprop through the network that uses it).
#ifndef MTQ_RL_SAC_EMBEDDING_H_
#define MTQ_RL_SAC_EMBEDDING_H_

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "core/nn/mlp.h"
#include "idl/config.pb.h"
#include "idl/nn.pb.h"

namespace mtq::rl {

using EmbeddingKind = mtq::config::SacConfig::Embedding;

// The fixed value of the embedding of task k (LEARNED: its initial identity-free
// value is random, so this returns e_k for it).
std::vector<float> FixedEmbedding(EmbeddingKind kind, int task, int num_tasks);
std::string EmbeddingName(EmbeddingKind kind);           // "SINE", "ONE_HOT", "LEARNED"
EmbeddingKind ParseEmbeddingName(const std::string& s);  // throws on an unknown name

class TaskEmbedding {
 public:
  TaskEmbedding() = default;
  TaskEmbedding(EmbeddingKind kind, int num_tasks);

  EmbeddingKind kind() const { return kind_; }
  int dim() const { return m_; }
  int num_tasks() const { return m_; }
  bool learned() const { return kind_ == mtq::config::SacConfig::LEARNED; }

  void Init(std::mt19937_64& rng);  // LEARNED: Xavier uniform M; others: no-op

  // Column i of x, rows [row0, row0 + dim), gets the embedding of task[i].
  void Fill(const int32_t* task, int batch, nn::Mat* x, int row0) const;
  // LEARNED: grads(:, task[i]) += d.col(i) (d is dim x batch). Others: no-op.
  void Accumulate(const int32_t* task, int batch, const nn::MatRef& d);

  // Trainable parameters (M, column-major, dim x num_tasks); empty unless LEARNED.
  nn::Vec& params() { return params_; }
  const nn::Vec& params() const { return params_; }
  nn::Vec& grads() { return grads_; }
  const nn::Vec& grads() const { return grads_; }
  void ZeroGrad() { grads_.setZero(); }
  const nn::Mat& table() const { return table_; }  // dim x num_tasks (fixed kinds)

  // Tensor "<prefix>M" (LEARNED only) and meta "<prefix>embedding", "<prefix>num_tasks".
  void Save(nn::NetParams* p, const std::string& prefix) const;
  void Load(const nn::NetParams& p, const std::string& prefix);

 private:
  EmbeddingKind kind_ = mtq::config::SacConfig::SINE;
  int m_ = 0;
  nn::Mat table_;  // fixed kinds
  nn::Vec params_, grads_;
};

}  // namespace mtq::rl

#endif  // MTQ_RL_SAC_EMBEDDING_H_
