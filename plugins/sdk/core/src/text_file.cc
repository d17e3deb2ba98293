#include "servotune/sdk/text_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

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
  // One read straight into the string when the size is known (regular files), then chunks for
  // whatever remains (pipes, or a file that grew).
  if (std::fseek(file.get(), 0, SEEK_END) == 0) {
    const long size = std::ftell(file.get());
    std::rewind(file.get());
    if (size > 0) {
      text->resize(static_cast<std::size_t>(size));
      text->resize(std::fread(text->data(), 1, text->size(), file.get()));
    }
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

MappedText::~MappedText() {
  if (map_ != nullptr) munmap(map_, size_);
}

Status MappedText::Open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return PathError("open", path);
  struct stat info {};
  if (fstat(fd, &info) == 0 && S_ISREG(info.st_mode) && info.st_size > 0) {
    void* map = mmap(nullptr, static_cast<std::size_t>(info.st_size), PROT_READ,
                     MAP_PRIVATE | MAP_POPULATE, fd, 0);
    if (map != MAP_FAILED) {
      ::close(fd);
      map_ = map;
      size_ = static_cast<std::size_t>(info.st_size);
      text_ = std::string_view(static_cast<const char*>(map_), size_);
      return Status::Ok();
    }
  }
  ::close(fd);
  RETURN_IF_ERROR(ReadTextFile(path, &copy_));
  text_ = copy_;
  return Status::Ok();
}

}  // namespace servotune::internal
