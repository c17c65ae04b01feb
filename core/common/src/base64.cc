#include "clothmpc/common/base64.h"

#include <cstdint>
#include <cstring>

#include "clothmpc/common/error.h"

namespace clothmpc {
namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

int Sextet(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

}  // namespace

std::string Base64Encode(const void* data, size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 3 <= size; i += 3) {
    const uint32_t v = (uint32_t{p[i]} << 16) | (uint32_t{p[i + 1]} << 8) | p[i + 2];
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(v >> s) & 63];
  }
  if (i < size) {
    const uint32_t v = (uint32_t{p[i]} << 16) | (i + 1 < size ? uint32_t{p[i + 1]} << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string Base64Float32(const std::vector<float>& values) {
  static_assert(sizeof(float) == 4, "binary32 floats");
  std::vector<unsigned char> bytes(values.size() * 4);
  for (size_t i = 0; i < values.size(); ++i) {
    uint32_t bits;
    std::memcpy(&bits, &values[i], 4);
    for (int b = 0; b < 4; ++b) bytes[4 * i + b] = static_cast<unsigned char>(bits >> (8 * b));
  }
  return Base64Encode(bytes.data(), bytes.size());
}

std::vector<unsigned char> Base64Decode(std::string_view text, const std::string& what) {
  if (text.size() % 4 != 0) {
    throw InputError(what + ": base64 text of " + std::to_string(text.size()) +
                     " characters; expected a multiple of 4");
  }
  std::vector<unsigned char> out;
  out.reserve(text.size() / 4 * 3);
  for (size_t i = 0; i < text.size(); i += 4) {
    uint32_t v = 0;
    int pad = 0;
    for (int j = 0; j < 4; ++j) {
      const char c = text[i + j];
      int s = 0;
      if (c == '=' && i + 4 == text.size() && j >= 2) {
        ++pad;
      } else if ((s = Sextet(c)) < 0 || pad > 0) {
        throw InputError(what + ": character " + std::to_string(i + j) + " is not base64");
      }
      v = (v << 6) | static_cast<uint32_t>(s);
    }
    out.push_back(static_cast<unsigned char>(v >> 16));
    if (pad < 2) out.push_back(static_cast<unsigned char>(v >> 8));
    if (pad < 1) out.push_back(static_cast<unsigned char>(v));
  }
  return out;
}

std::vector<float> Base64ToFloat32(std::string_view text, const std::string& what) {
  const std::vector<unsigned char> bytes = Base64Decode(text, what);
  if (bytes.size() % 4 != 0) {
    throw InputError(what + ": " + std::to_string(bytes.size()) + " bytes; expected whole float32 values (a multiple of 4)");
  }
  std::vector<float> out(bytes.size() / 4);
  for (size_t i = 0; i < out.size(); ++i) {
    uint32_t bits = 0;
    for (int b = 0; b < 4; ++b) bits |= uint32_t{bytes[4 * i + b]} << (8 * b);
    std::memcpy(&out[i], &bits, 4);
  }
  return out;
}

}  // namespace clothmpc
