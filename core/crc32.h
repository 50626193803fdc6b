// CRC-32 (IEEE 802.3, computed by zlib) for checkpoints, WAL records,
// datasets and weight messages.
#ifndef MTQ_CORE_CRC32_H_
#define MTQ_CORE_CRC32_H_

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace mtq {

// Continues `crc` (0 to start) over `size` bytes.
uint32_t Crc32(const void* data, size_t size, uint32_t crc = 0);
inline uint32_t Crc32(std::string_view s, uint32_t crc = 0) {
  return Crc32(s.data(), s.size(), crc);
}

}  // namespace mtq

#endif  // MTQ_CORE_CRC32_H_
