// The host side of the plugin ABI: dlopen a plugin library, check its API version, run it with C++
// callbacks. Used by the CLI (--local) and by the server's worker processes.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "servotune/plugin.h"
#include "servotune/sdk/plugin_directory.h"  // DefaultPluginDirectory()
#include "servotune/sdk/status.h"

namespace servotune::plugin {

using ProgressFn = std::function<void(double progress, int64_t iteration, double objective,
                                      std::string_view message)>;
using CancelledFn = std::function<bool()>;

struct RunOutcome {
  Status status;       // ok, or the plugin's error
  std::string result;  // serialized result message when ok
};

class LoadedPlugin {
 public:
  // Opens `path` and reads its descriptor; refuses a library without the entry point or built
  // against another SERVOTUNE_PLUGIN_API_VERSION, with the reason in the Status.
  static StatusOr<std::shared_ptr<LoadedPlugin>> Open(const std::string& path);
  ~LoadedPlugin();
  LoadedPlugin(const LoadedPlugin&) = delete;
  LoadedPlugin& operator=(const LoadedPlugin&) = delete;

  const std::string& path() const { return path_; }
  std::string name() const { return descriptor_->name; }
  std::string version() const { return descriptor_->version; }
  std::string request_type() const { return descriptor_->request_type; }
  std::string result_type() const { return descriptor_->result_type; }

  RunOutcome Run(std::string_view request, const ProgressFn& progress = {},
                 const CancelledFn& cancelled = {}) const;

 private:
  LoadedPlugin(void* handle, const servotune_plugin_descriptor* d, std::string path)
      : handle_(handle), descriptor_(d), path_(std::move(path)) {}
  void* handle_;
  const servotune_plugin_descriptor* descriptor_;
  std::string path_;
};

// Every servotune_*.so in a plugin path (one directory, or several separated by ':' as in PATH), by
// plugin name. Libraries that fail to load are listed in `refused` with their reason (the caller
// logs them); they do not stop the others. A name found twice is refused the second time.
struct PluginSet {
  std::map<std::string, std::shared_ptr<LoadedPlugin>> plugins;
  std::vector<std::pair<std::string, Status>> refused;  // (path, reason)

  const LoadedPlugin* Find(const std::string& name) const;
};
PluginSet LoadPluginDirectory(const std::string& plugin_path);

}  // namespace servotune::plugin
