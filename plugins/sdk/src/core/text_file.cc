#include "core/text_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

namespace servotune::internal {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

Status PathError(const char* what, const std::string& path) {
  return InvalidArgument(
      "", std::string("cannot ") + what + " '" + path + "': " + std::strerror(errno));
}

}  // namespace

Status ReadTextFile(const std::string& path, std::string* text) {
  text->clear();
  File file(std::fopen(path.c_str(), "rb"));
  if (!file) return PathError("open", path);
  // One read of the whole file when its size is known (regular files), chunks otherwise (pipes).
  if (std::fseek(file.get(), 0, SEEK_END) == 0) {
    const long size = std::ftell(file.get());
    if (size > 0) text->reserve(static_cast<std::size_t>(size));
    std::rewind(file.get());
  }
  char buffer[1 << 16];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof(buffer), file.get())) > 0;)
    text->append(buffer, n);
  if (std::ferror(file.get())) return PathError("read", path);
  return Status::Ok();
}

Status WriteTextFile(const std::string& path, const std::string& text) {
  File file(std::fopen(path.c_str(), "wb"));
  if (!file) return PathError("write", path);
  if (std::fwrite(text.data(), 1, text.size(), file.get()) != text.size())
    return PathError("write", path);
  if (std::fclose(file.release()) != 0) return PathError("write", path);
  return Status::Ok();
}

}  // namespace servotune::internal
