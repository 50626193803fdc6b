#include "core/nn/serialize.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace mtq::nn {

static_assert(sizeof(float) == 4, "float32");

void PutTensor(Tensor* t, const std::string& name, const std::vector<int>& shape,
               const float* data) {
  size_t n = 1;
  t->set_name(name);
  t->clear_shape();
  for (int d : shape) {
    t->add_shape(d);
    n *= static_cast<size_t>(d);
  }
  t->set_data(reinterpret_cast<const char*>(data), n * sizeof(float));  // x86: little-endian
}

void PutTensor(NetParams* p, const std::string& name, const std::vector<int>& shape,
               const float* data) {
  PutTensor(p->add_tensor(), name, shape, data);
}

const Tensor* FindTensor(const NetParams& p, const std::string& name) {
  for (const Tensor& t : p.tensor()) {
    if (t.name() == name) return &t;
  }
  return nullptr;
}

void GetTensor(const Tensor& t, size_t n, float* out) {
  if (t.data().size() != n * sizeof(float)) {
    throw std::runtime_error("tensor " + t.name() + ": " + std::to_string(t.data().size() / 4) +
                             " floats, expected " + std::to_string(n));
  }
  std::memcpy(out, t.data().data(), n * sizeof(float));
}

void GetTensor(const NetParams& p, const std::string& name, size_t n, float* out) {
  const Tensor* t = FindTensor(p, name);
  if (!t) throw std::runtime_error("tensor " + name + " missing in NetParams " + p.kind());
  GetTensor(*t, n, out);
}

std::string GetMeta(const NetParams& p, const std::string& key) {
  auto it = p.meta().find(key);
  if (it == p.meta().end()) throw std::runtime_error("meta " + key + " missing in " + p.kind());
  return it->second;
}

bool AllFinite(const Tensor& t) {
  const std::string& d = t.data();
  for (size_t i = 0; i + sizeof(float) <= d.size(); i += sizeof(float)) {
    float x;
    std::memcpy(&x, d.data() + i, sizeof x);
    if (!std::isfinite(x)) return false;
  }
  return true;
}

bool AllFinite(const NetParams& p) {
  return std::all_of(p.tensor().begin(), p.tensor().end(),
                     [](const Tensor& t) { return AllFinite(t); });
}

}  // namespace mtq::nn
