// Whole-file text I/O for the readers and writers of the core and the sdk. Errors name the path and
// the system's reason; they are kInvalidArgument, since the path came from the user.
#pragma once

#include <string>
#include <string_view>

#include "servotune/sdk/status.h"

namespace servotune::internal {

Status ReadTextFile(const std::string& path, std::string* text);
Status WriteTextFile(const std::string& path, const std::string& text);

// A whole file's text without copying it: a read-only memory map of a regular file (falling back
// to ReadTextFile for pipes and other files that cannot be mapped). For large inputs (the HDD
// benchmark's 2.4 MB CSV files) this saves a copy and the page faults of a fresh buffer.
class MappedText {
 public:
  MappedText() = default;
  MappedText(const MappedText&) = delete;
  MappedText& operator=(const MappedText&) = delete;
  ~MappedText();

  Status Open(const std::string& path);
  std::string_view text() const { return text_; }

 private:
  void* map_ = nullptr;
  std::size_t size_ = 0;
  std::string copy_;  // the fallback
  std::string_view text_;
};

}  // namespace servotune::internal
