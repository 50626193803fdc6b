// Fixed-width integers in file headers, stored little-endian whatever the
// host (the WAL's record headers, the dataset preamble).
#ifndef MTQ_CORE_LITTLE_ENDIAN_H_
#define MTQ_CORE_LITTLE_ENDIAN_H_

#include <cstdint>

namespace mtq {

inline void PutU32(uint32_t v, char* p) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}

inline uint32_t GetU32(const char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(static_cast<uint8_t>(p[i])) << (8 * i);
  return v;
}

}  // namespace mtq

#endif  // MTQ_CORE_LITTLE_ENDIAN_H_
