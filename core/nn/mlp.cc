#include "core/nn/mlp.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/nn/gemm.h"
#include "core/nn/random.h"
#include "core/nn/serialize.h"

namespace mtq::nn {
namespace {

// *c (ldc rows) = op(a) op(b), on the process's GEMM backend (core/nn/gemm.h).
template <typename A, typename B>
void Product(const A& a, bool ta, const B& b, bool tb, float* c, Eigen::Index ldc) {
  const auto m = ta ? a.cols() : a.rows(), k = ta ? a.rows() : a.cols();
  const auto n = tb ? b.rows() : b.cols();
  Gemm(ta, tb, static_cast<int>(m), static_cast<int>(n), static_cast<int>(k), a.data(),
       static_cast<int>(std::max<Eigen::Index>(1, a.outerStride())), b.data(),
       static_cast<int>(std::max<Eigen::Index>(1, b.outerStride())), 0.f, c,
       static_cast<int>(std::max<Eigen::Index>(1, ldc)));
}

}  // namespace

void DenseForward(const CMatMap& W, const CVecMap& b, const MatRef& x, bool relu, Mat* y) {
  y->resize(W.rows(), x.cols());
  Product(W, false, x, false, y->data(), y->rows());
  if (relu) {
    y->array() = (y->colwise() + b).array().max(0.f);
  } else {
    y->colwise() += b;
  }
}

void DenseBackward(const CMatMap& W, const MatRef& x, const MatRef& dy, MatMap* dW, VecMap* db,
                   Mat* dx) {
  if (dW) Product(dy, false, x, true, dW->data(), dW->rows());
  if (db) *db = dy.rowwise().sum();
  if (dx) {
    dx->resize(W.cols(), dy.cols());
    Product(W, true, dy, false, dx->data(), dx->rows());
  }
}

void ReluBackward(const MatRef& y, Mat* dy) {
  const Eigen::Index n = dy->size();
  float* d = dy->data();
  if (y.outerStride() == y.rows()) {
    const float* a = y.data();
    for (Eigen::Index i = 0; i < n; ++i) d[i] = a[i] > 0.f ? d[i] : 0.f;  // vectorises (masks)
  } else {
    dy->array() *= (y.array() > 0.f).cast<float>();
  }
}

void XavierUniform(std::mt19937_64& rng, float* w, int fan_out, int fan_in) {
  const float a = std::sqrt(6.0f / static_cast<float>(fan_in + fan_out));
  const size_t n = static_cast<size_t>(fan_out) * fan_in;
  for (size_t i = 0; i < n; ++i) w[i] = (2.0f * Uniform01(rng) - 1.0f) * a;
}

namespace {
constexpr float kLayerNormEps = 1e-5f;
}  // namespace

MLP::MLP(std::vector<int> sizes, bool layer_norm)
    : sizes_(std::move(sizes)), layer_norm_(layer_norm) {
  if (sizes_.size() < 2) throw std::invalid_argument("MLP needs at least {in, out}");
  size_t off = 0;
  for (int l = 0; l < num_layers(); ++l) {
    w_off_.push_back(off);
    off += static_cast<size_t>(sizes_[l + 1]) * sizes_[l];
    b_off_.push_back(off);
    off += sizes_[l + 1];
    g_off_.push_back(off);
    beta_off_.push_back(off);
    if (layer_norm_ && l + 1 < num_layers()) {
      beta_off_.back() += sizes_[l + 1];
      off += 2 * static_cast<size_t>(sizes_[l + 1]);
    }
  }
  params_ = Vec::Zero(off);
  grads_ = Vec::Zero(off);
  act_.resize(num_layers());
  dz_.resize(num_layers());
  if (layer_norm_) {
    norm_.resize(num_layers());
    inv_std_.resize(num_layers());
    for (int l = 0; l + 1 < num_layers(); ++l) ln_gain(l).setOnes();
  }
}

void MLP::XavierInit(std::mt19937_64& rng) {
  for (int l = 0; l < num_layers(); ++l) {
    XavierUniform(rng, params_.data() + w_off_[l], sizes_[l + 1], sizes_[l]);
    b(l).setZero();
    if (layer_norm_ && l + 1 < num_layers()) {
      ln_gain(l).setOnes();
      ln_bias(l).setZero();
    }
  }
}

void MLP::LayerNormRelu(int l, Mat* z, Mat* norm, RowVec* inv_std) const {
  const Eigen::Index H = z->rows(), B = z->cols();
  const CVecMap g = ln_gain(l), beta = ln_bias(l);
  if (norm) norm->resize(H, B);
  if (inv_std) inv_std->resize(B);
  for (Eigen::Index c = 0; c < B; ++c) {
    auto col = z->col(c);
    const float mean = col.mean();
    const float var = (col.array() - mean).square().mean();
    const float is = 1.f / std::sqrt(var + kLayerNormEps);
    if (norm) norm->col(c) = (col.array() - mean) * is;
    if (inv_std) (*inv_std)(c) = is;
    col = (((col.array() - mean) * is) * g.array() + beta.array()).max(0.f).matrix();
  }
}

const Mat& MLP::Forward() {
  const int L = num_layers();
  for (int l = 0; l < L; ++l) {
    const Mat& x = l == 0 ? in_ : act_[l - 1];
    Mat& y = act_[l];
    y.resize(sizes_[l + 1], x.cols());
    Product(W(l), false, x, false, y.data(), y.rows());
    if (l + 1 < L && layer_norm_) {
      y.colwise() += b(l);
      LayerNormRelu(l, &y, &norm_[l], &inv_std_[l]);
    } else if (l + 1 < L) {
      y.array() = (y.colwise() + b(l)).array().max(0.f);
    } else {
      y.colwise() += b(l);
    }
  }
  return act_.back();
}

void MLP::Backward(const MatRef& d_out, bool weight_grads, Mat* d_in, int in_row_begin, int in_rows,
                   TwoLanes* lanes) {
  const int L = num_layers();
  const Eigen::Index B = d_out.cols();
  dz_[L - 1] = d_out;
  for (int l = L - 1; l >= 0; --l) {
    // Layer l's weight gradients and the gradient it passes down read dz_[l]
    // and write apart (grads_ of layer l; dz_[l - 1], the LayerNorm grads of
    // layer l - 1, d_in): they may run on two lanes.
    const auto weights = [&] {
      if (!weight_grads) return;
      const Mat& x = l == 0 ? in_ : act_[l - 1];
      MatMap dw = dW(l);
      Product(dz_[l], false, x, true, dw.data(), dw.rows());
      if (ones_.size() != B) ones_ = Vec::Ones(B);
      db(l).noalias() = dz_[l] * ones_;  // row sums as one GEMV
    };
    const auto down = [&] { BackwardInput(l, weight_grads, d_in, in_row_begin, in_rows); };
    if (lanes != nullptr) {
      lanes->Run(down, weights);
    } else {
      weights();
      down();
    }
  }
}

void MLP::BackwardInput(int l, bool weight_grads, Mat* d_in, int in_row_begin, int in_rows) {
  const Eigen::Index B = dz_[l].cols();
  if (l > 0) {
    Mat& d = dz_[l - 1];
    d.resize(sizes_[l], B);
    Product(W(l), true, dz_[l], false, d.data(), d.rows());
    ReluBackward(act_[l - 1], &d);
    if (layer_norm_) {
      // d is the gradient at g n + beta; carry it back through the normalisation.
      const int k = l - 1;
      const Mat& n = norm_[k];
      if (weight_grads) {
        VecMap(grads_.data() + g_off_[k], sizes_[l]) = (d.array() * n.array()).rowwise().sum();
        VecMap(grads_.data() + beta_off_[k], sizes_[l]) = d.rowwise().sum();
      }
      dn_ = d.array().colwise() * ln_gain(k).array();
      const float H = static_cast<float>(sizes_[l]);
      sum_dn_.noalias() = dn_.colwise().sum();
      sum_dn_n_.noalias() = (dn_.array() * n.array()).matrix().colwise().sum();
      for (Eigen::Index c = 0; c < B; ++c) {
        d.col(c) = (inv_std_[k](c) / H) *
                   (H * dn_.col(c).array() - sum_dn_(c) - n.col(c).array() * sum_dn_n_(c)).matrix();
      }
    }
  } else if (d_in) {
    const int rows = in_rows < 0 ? in_dim() - in_row_begin : in_rows;
    d_in->resize(rows, B);
    Product(W(0).middleCols(in_row_begin, rows), true, dz_[0], false, d_in->data(), rows);
  }
}

void MLP::Predict(const MatRef& x, Mat* out, Mat* sa, Mat* sb) const {
  const int L = num_layers();
  const Mat* cur = nullptr;
  for (int l = 0; l < L; ++l) {
    Mat* y = (l + 1 == L) ? out : (l % 2 == 0 ? sa : sb);
    y->resize(sizes_[l + 1], x.cols());
    if (l == 0) {
      Product(W(0), false, x, false, y->data(), y->rows());
    } else {
      Product(W(l), false, *cur, false, y->data(), y->rows());
    }
    if (l + 1 < L && layer_norm_) {
      y->colwise() += b(l);
      LayerNormRelu(l, y, nullptr, nullptr);
    } else if (l + 1 < L) {
      y->array() = (y->colwise() + b(l)).array().max(0.f);
    } else {
      y->colwise() += b(l);
    }
    cur = y;
  }
}

int64_t MLP::MacsPerSample() const {
  int64_t m = 0;
  for (int l = 0; l < num_layers(); ++l) m += static_cast<int64_t>(sizes_[l]) * sizes_[l + 1];
  return m;
}

std::string JoinSizes(const std::vector<int>& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i) out += ',';
    out += std::to_string(s[i]);
  }
  return out;
}

std::vector<int> ParseSizes(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) out.push_back(std::stoi(tok));
  return out;
}

void MLP::Save(NetParams* p, const std::string& prefix) const {
  (*p->mutable_meta())[prefix + "sizes"] = JoinSizes(sizes_);
  if (layer_norm_) (*p->mutable_meta())[prefix + "layer_norm"] = "1";
  for (int l = 0; l < num_layers(); ++l) {
    const std::string n = prefix + "l" + std::to_string(l);
    PutTensor(p, n + ".W", {sizes_[l + 1], sizes_[l]}, params_.data() + w_off_[l]);
    PutTensor(p, n + ".b", {sizes_[l + 1]}, params_.data() + b_off_[l]);
    if (layer_norm_ && l + 1 < num_layers()) {
      PutTensor(p, n + ".ln_g", {sizes_[l + 1]}, params_.data() + g_off_[l]);
      PutTensor(p, n + ".ln_b", {sizes_[l + 1]}, params_.data() + beta_off_[l]);
    }
  }
}

void MLP::Load(const NetParams& p, const std::string& prefix) {
  auto it = p.meta().find(prefix + "sizes");
  if (it != p.meta().end() && ParseSizes(it->second) != sizes_) {
    throw std::runtime_error("MLP " + prefix + ": sizes " + it->second +
                             " != " + JoinSizes(sizes_));
  }
  const auto ln = p.meta().find(prefix + "layer_norm");
  const bool file_ln = ln != p.meta().end() && ln->second == "1";
  if (file_ln != layer_norm_) {
    throw std::runtime_error("MLP " + prefix + ": layer_norm " + (file_ln ? "on" : "off") +
                             " in the parameters, " + (layer_norm_ ? "on" : "off") + " here");
  }
  for (int l = 0; l < num_layers(); ++l) {
    const std::string n = prefix + "l" + std::to_string(l);
    GetTensor(p, n + ".W", static_cast<size_t>(sizes_[l + 1]) * sizes_[l],
              params_.data() + w_off_[l]);
    GetTensor(p, n + ".b", sizes_[l + 1], params_.data() + b_off_[l]);
    if (layer_norm_ && l + 1 < num_layers()) {
      GetTensor(p, n + ".ln_g", sizes_[l + 1], params_.data() + g_off_[l]);
      GetTensor(p, n + ".ln_b", sizes_[l + 1], params_.data() + beta_off_[l]);
    }
  }
}

}  // namespace mtq::nn
