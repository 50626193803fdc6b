#include "core/crc32.h"

#include <zlib.h>

namespace mtq {

// zlib's crc32_z: the same polynomial, reflection and final xor as the table
// this file held before, so files checksummed by earlier builds still verify.
uint32_t Crc32(const void* data, size_t size, uint32_t crc) {
  if (size == 0) return crc;  // zlib returns 0 for a null buffer, whatever crc was
  return static_cast<uint32_t>(
      crc32_z(crc, static_cast<const Bytef*>(data), static_cast<z_size_t>(size)));
}

}  // namespace mtq
