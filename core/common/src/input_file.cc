#include "clothmpc/common/input_file.h"

#include <cerrno>
#include <cstring>
#include <fstream>

#include "clothmpc/common/error.h"

namespace clothmpc {
namespace fs = std::filesystem;

std::string ByteBoundText(std::uintmax_t bytes) {
  if (bytes >= (std::uintmax_t{1} << 30) && bytes % (std::uintmax_t{1} << 30) == 0) {
    return std::to_string(bytes >> 30) + " GiB";
  }
  if (bytes >= (std::uintmax_t{1} << 20) && bytes % (std::uintmax_t{1} << 20) == 0) {
    return std::to_string(bytes >> 20) + " MiB";
  }
  return std::to_string(bytes) + " bytes";
}

void CheckInputFile(const fs::path& path, std::uintmax_t max_bytes, std::string_view what) {
  const std::string shown = path.string();
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found) throw InputError(shown + ": no such file");
  if (ec) throw InputError(shown + ": cannot open (" + ec.message() + ")");
  const char* special = nullptr;
  switch (st.type()) {
    case fs::file_type::regular: break;
    case fs::file_type::directory:
      throw InputError(shown + ": is a directory, expected " + std::string(what));
    case fs::file_type::fifo: special = "a FIFO"; break;
    case fs::file_type::character: special = "a character device"; break;
    case fs::file_type::block: special = "a block device"; break;
    case fs::file_type::socket: special = "a socket"; break;
    default: special = "not a regular file"; break;
  }
  if (special != nullptr) {
    throw InputError(shown + ": is " + special + ", not a regular file; expected " + std::string(what));
  }
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > max_bytes) {
    throw InputError(shown + ": " + std::to_string(size) + " bytes, more than the " + ByteBoundText(max_bytes) +
                     " allowed for " + std::string(what));
  }
}

std::string ReadInputFile(const fs::path& path, std::uintmax_t max_bytes, std::string_view what) {
  CheckInputFile(path, max_bytes, what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open (" + std::strerror(errno) + ")");
  std::string text;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    text.append(buffer, static_cast<size_t>(in.gcount()));
    if (text.size() > max_bytes) {
      throw InputError(path.string() + ": more than the " + ByteBoundText(max_bytes) + " allowed for " +
                       std::string(what) + " (the file grew while it was read)");
    }
  }
  if (in.bad()) throw InputError(path.string() + ": read error");
  return text;
}

}  // namespace clothmpc
