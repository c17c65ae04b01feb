// Base64 (RFC 4648, with padding) for binary blocks inside JSON and HTML: the mesh log of a run
// and the data `clothmpc view` embeds (docs/viewer.md "File format").
#ifndef CLOTHMPC_COMMON_BASE64_H_
#define CLOTHMPC_COMMON_BASE64_H_

#include <string>
#include <string_view>
#include <vector>

namespace clothmpc {

/// Encodes `size` bytes at `data`.
std::string Base64Encode(const void* data, size_t size);

/// Encodes floats as little-endian IEEE 754 binary32 (the layout of a JavaScript Float32Array).
std::string Base64Float32(const std::vector<float>& values);

/// Decodes `text`. @throws InputError "<what>: ..." on a character outside the alphabet or a
/// length that is not a multiple of 4.
std::vector<unsigned char> Base64Decode(std::string_view text, const std::string& what);

/// Decodes little-endian binary32 values. @throws InputError naming `what` when the byte count
/// is not a multiple of 4.
std::vector<float> Base64ToFloat32(std::string_view text, const std::string& what);

}  // namespace clothmpc

#endif  // CLOTHMPC_COMMON_BASE64_H_
