// Dense layers, ReLU and multi-layer perceptrons on Eigen, float32.
//
// Layout: activations are features x batch, column-major, so that one layer
// over a whole batch is one GEMM (Y = W * X). A batch of mtq::Batch (sample-
// major) maps onto such a matrix without a copy. Each MLP keeps its weights and
// gradients in one flat vector (params()/grads()) so that Adam, gradient-norm
// clipping and Polyak averaging are single vector loops; layer views are
// Eigen::Map's into it. Buffers are allocated on the first pass at a batch size
// and reused afterwards (no heap allocation in steady state).
#ifndef MTQ_CORE_NN_MLP_H_
#define MTQ_CORE_NN_MLP_H_

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/nn/two_lanes.h"
#include "idl/nn.pb.h"

namespace mtq::nn {

using Mat = Eigen::MatrixXf;  // column-major
using Vec = Eigen::VectorXf;
using RowVec = Eigen::RowVectorXf;
using MatMap = Eigen::Map<Mat>;
using CMatMap = Eigen::Map<const Mat>;
using VecMap = Eigen::Map<Vec>;
using CVecMap = Eigen::Map<const Vec>;
using MatRef = Eigen::Ref<const Mat>;

// --- building blocks (what MLP is made of) --------------------------------
// y = W x + b (+ ReLU when relu): y is out x B, x in x B.
void DenseForward(const CMatMap& W, const CVecMap& b, const MatRef& x, bool relu, Mat* y);
// Given dy (gradient at the layer's pre-activation), sets dW = dy x^T,
// db = sum_cols dy (when dW/db non-null) and sets dx = W^T dy (when non-null).
void DenseBackward(const CMatMap& W, const MatRef& x, const MatRef& dy, MatMap* dW, VecMap* db,
                   Mat* dx);
// dy *= (y > 0), y the ReLU's output.
void ReluBackward(const MatRef& y, Mat* dy);

// Xavier/Glorot uniform: U(-a, a), a = sqrt(6 / (fan_in + fan_out)).
void XavierUniform(std::mt19937_64& rng, float* w, int fan_out, int fan_in);

class MLP {
 public:
  MLP() = default;
  // sizes = {in, hidden..., out}: Dense+ReLU for each hidden layer, linear output.
  // layer_norm: Dense -> LayerNorm (gain g, bias beta) -> ReLU in every hidden
  // layer, as RLPD's and TD-MPC2's critics.
  explicit MLP(std::vector<int> sizes, bool layer_norm = false);
  bool layer_norm() const { return layer_norm_; }

  int in_dim() const { return sizes_.front(); }
  int out_dim() const { return sizes_.back(); }
  int num_layers() const { return static_cast<int>(sizes_.size()) - 1; }
  const std::vector<int>& sizes() const { return sizes_; }

  Vec& params() { return params_; }
  const Vec& params() const { return params_; }
  Vec& grads() { return grads_; }
  const Vec& grads() const { return grads_; }
  MatMap W(int l) { return MatMap(params_.data() + w_off_[l], sizes_[l + 1], sizes_[l]); }
  CMatMap W(int l) const { return CMatMap(params_.data() + w_off_[l], sizes_[l + 1], sizes_[l]); }
  VecMap b(int l) { return VecMap(params_.data() + b_off_[l], sizes_[l + 1]); }
  CVecMap b(int l) const { return CVecMap(params_.data() + b_off_[l], sizes_[l + 1]); }
  MatMap dW(int l) { return MatMap(grads_.data() + w_off_[l], sizes_[l + 1], sizes_[l]); }
  VecMap db(int l) { return VecMap(grads_.data() + b_off_[l], sizes_[l + 1]); }
  // LayerNorm gain and bias of hidden layer l (layer_norm() only).
  VecMap ln_gain(int l) { return VecMap(params_.data() + g_off_[l], sizes_[l + 1]); }
  CVecMap ln_gain(int l) const { return CVecMap(params_.data() + g_off_[l], sizes_[l + 1]); }
  VecMap ln_bias(int l) { return VecMap(params_.data() + beta_off_[l], sizes_[l + 1]); }
  CVecMap ln_bias(int l) const { return CVecMap(params_.data() + beta_off_[l], sizes_[l + 1]); }

  void XavierInit(std::mt19937_64& rng);  // weights Xavier uniform, biases 0
  void ZeroGrad() { grads_.setZero(); }

  // Training passes. Fill input(B) (in_dim x B), then Forward(); Backward uses
  // the activations of the last Forward.
  Mat& input(int batch) {
    in_.resize(in_dim(), batch);
    return in_;
  }
  const Mat& input() const { return in_; }
  const Mat& Forward();
  const Mat& Forward(const MatRef& x) {
    in_ = x;
    return Forward();
  }
  const Mat& output() const { return act_.back(); }
  // d_out: out_dim x B. weight_grads: SET grads() to this pass's gradient (no
  // ZeroGrad needed; one backward per loss). d_in (optional):
  // gradient w.r.t. input rows [in_row_begin, in_row_begin + in_rows) (all when
  // in_rows < 0); not computed at all when null. lanes: each layer's weight
  // gradients beside the gradient it passes down (the same values as without;
  // not from inside another Run of the same lanes).
  void Backward(const MatRef& d_out, bool weight_grads, Mat* d_in = nullptr, int in_row_begin = 0,
                int in_rows = -1, TwoLanes* lanes = nullptr);

  // Inference without touching the training buffers (const; the caller owns
  // the two scratch matrices, which are reused across calls).
  void Predict(const MatRef& x, Mat* out, Mat* scratch_a, Mat* scratch_b) const;

  int64_t MacsPerSample() const;  // multiply-adds of one forward pass per sample

  // Tensors "<prefix>l<i>.W" (shape {out, in}, column-major data) and
  // "<prefix>l<i>.b" (with LayerNorm also "<prefix>l<i>.ln_g", ".ln_b"); meta
  // "<prefix>sizes" = "in,h,...,out" and "<prefix>layer_norm" = "1" when on.
  void Save(NetParams* p, const std::string& prefix = "") const;
  // Throws std::runtime_error when a tensor is missing, its shape differs or
  // the file's LayerNorm setting is not this MLP's.
  void Load(const NetParams& p, const std::string& prefix = "");

 private:
  // y = relu(g (z - mean) / sqrt(var + eps) + beta) over the rows of z, per
  // column; keeps the normalised z and 1/std in *norm, *inv_std when non-null.
  void LayerNormRelu(int l, Mat* z, Mat* norm, RowVec* inv_std) const;
  // Backward's gradient below layer l: dz_[l - 1] (with the LayerNorm gain and
  // bias gradients of layer l - 1 when weight_grads), or d_in for l = 0.
  void BackwardInput(int l, bool weight_grads, Mat* d_in, int in_row_begin, int in_rows);

  std::vector<int> sizes_;
  bool layer_norm_ = false;
  std::vector<size_t> w_off_, b_off_, g_off_, beta_off_;
  Vec params_, grads_;
  Mat in_;
  std::vector<Mat> act_;         // act_[l]: output of layer l (post-ReLU when hidden)
  std::vector<Mat> dz_;          // gradient at layer l's pre-activation
  std::vector<Mat> norm_;        // LayerNorm: layer l's normalised pre-activation
  std::vector<RowVec> inv_std_;  // LayerNorm: its 1/std per sample
  Mat dn_;                       // LayerNorm backward scratch
  RowVec sum_dn_, sum_dn_n_;     // (per sample), reused: no allocation per pass
  Vec ones_;                     // batch-sized ones (bias gradients)
};

// "46,256,256,8" <-> {46, 256, 256, 8}
std::string JoinSizes(const std::vector<int>& s);
std::vector<int> ParseSizes(const std::string& s);

}  // namespace mtq::nn

#endif  // MTQ_CORE_NN_MLP_H_
