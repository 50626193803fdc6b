// Tensors of mtq.nn.NetParams / AdamState: float32 little-endian bytes, shape
// {rows, cols} of the column-major Eigen buffer (a vector is {n}).
#ifndef MTQ_CORE_NN_SERIALIZE_H_
#define MTQ_CORE_NN_SERIALIZE_H_

#include <string>
#include <vector>

#include "idl/nn.pb.h"

namespace mtq::nn {

void PutTensor(Tensor* t, const std::string& name, const std::vector<int>& shape,
               const float* data);
void PutTensor(NetParams* p, const std::string& name, const std::vector<int>& shape,
               const float* data);
const Tensor* FindTensor(const NetParams& p, const std::string& name);  // nullptr if absent
// Copies a tensor of exactly n floats into out; throws std::runtime_error otherwise.
void GetTensor(const Tensor& t, size_t n, float* out);
void GetTensor(const NetParams& p, const std::string& name, size_t n, float* out);
std::string GetMeta(const NetParams& p, const std::string& key);  // throws if absent
// Whether every value of every tensor is finite (no NaN or infinity).
bool AllFinite(const Tensor& t);
bool AllFinite(const NetParams& p);

}  // namespace mtq::nn

#endif  // MTQ_CORE_NN_SERIALIZE_H_
