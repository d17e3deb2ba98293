#include "servotune/sdk/plugin_loader.h"

#include <dlfcn.h>

#include <algorithm>
#include <filesystem>

namespace servotune::plugin {

StatusOr<std::shared_ptr<LoadedPlugin>> LoadedPlugin::Open(const std::string& path) {
  // RTLD_LOCAL: two plugins may carry symbols of the same name; each keeps its own.
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* err = dlerror();
    return InvalidArgument("plugin_dir", err ? err : "dlopen failed");
  }
  auto entry =
      reinterpret_cast<servotune_plugin_entry_fn>(dlsym(handle, SERVOTUNE_PLUGIN_ENTRY_POINT));
  if (entry == nullptr) {
    dlclose(handle);
    return InvalidArgument("plugin_dir",
                           "no entry point " SERVOTUNE_PLUGIN_ENTRY_POINT "() in " + path);
  }
  const servotune_plugin_descriptor* d = entry();
  if (d == nullptr || d->name == nullptr || d->run == nullptr || d->release_output == nullptr ||
      d->request_type == nullptr || d->result_type == nullptr || d->version == nullptr) {
    dlclose(handle);
    return InvalidArgument("plugin_dir", "incomplete plugin descriptor in " + path);
  }
  if (d->api_version != SERVOTUNE_PLUGIN_API_VERSION) {
    std::string msg = "plugin '" + std::string(d->name) + "' in " + path +
                      " was built for plugin API version " + std::to_string(d->api_version) +
                      ", this host speaks " + std::to_string(SERVOTUNE_PLUGIN_API_VERSION);
    dlclose(handle);
    return InvalidArgument("plugin_dir", msg);
  }
  return std::shared_ptr<LoadedPlugin>(new LoadedPlugin(handle, d, path));
}

LoadedPlugin::~LoadedPlugin() {
  if (handle_ != nullptr) dlclose(handle_);
}

namespace {
struct Callbacks {
  const ProgressFn* progress;
  const CancelledFn* cancelled;
  static void Report(void* ctx, double p, int64_t it, double obj, const char* msg) {
    auto* self = static_cast<Callbacks*>(ctx);
    if (*self->progress) (*self->progress)(p, it, obj, msg ? msg : "");
  }
  static int IsCancelled(void* ctx) {
    auto* self = static_cast<Callbacks*>(ctx);
    return (*self->cancelled && (*self->cancelled)()) ? 1 : 0;
  }
};
}  // namespace

RunOutcome LoadedPlugin::Run(std::string_view request, const ProgressFn& progress,
                             const CancelledFn& cancelled) const {
  Callbacks cb{&progress, &cancelled};
  servotune_progress_sink sink{&cb, &Callbacks::Report};
  servotune_cancel_token token{&cb, &Callbacks::IsCancelled};
  servotune_run_output out{};
  descriptor_->run(reinterpret_cast<const uint8_t*>(request.data()), request.size(), &sink, &token,
                   &out);
  RunOutcome outcome;
  if (out.code == 0) {
    if (out.result != nullptr) {
      outcome.result.assign(reinterpret_cast<const char*>(out.result), out.result_size);
    }
  } else {
    outcome.status = StatusAt(static_cast<StatusCode>(out.code), out.field ? out.field : "",
                              out.message ? out.message : "");
  }
  descriptor_->release_output(&out);
  return outcome;
}

const LoadedPlugin* PluginSet::Find(const std::string& name) const {
  auto it = plugins.find(name);
  return it == plugins.end() ? nullptr : it->second.get();
}

PluginSet LoadPluginDirectory(const std::string& plugin_path) {
  PluginSet set;
  std::vector<std::string> paths;
  size_t begin = 0;
  while (begin <= plugin_path.size()) {
    size_t end = plugin_path.find(':', begin);
    if (end == std::string::npos) end = plugin_path.size();
    const std::string directory = plugin_path.substr(begin, end - begin);
    begin = end + 1;
    if (directory.empty()) continue;
    std::error_code ec;
    std::vector<std::string> in_directory;
    for (const auto& e : std::filesystem::directory_iterator(directory, ec)) {
      const std::string file = e.path().filename().string();
      if (file.rfind("servotune_", 0) == 0 && e.path().extension() == ".so") {
        in_directory.push_back(e.path().string());
      }
    }
    if (ec) {
      set.refused.emplace_back(
          directory,
          InvalidArgument("plugin_dir", "cannot read plugin directory: " + ec.message()));
      continue;
    }
    std::sort(in_directory.begin(), in_directory.end());
    paths.insert(paths.end(), in_directory.begin(), in_directory.end());
  }
  for (const auto& path : paths) {
    auto plugin = LoadedPlugin::Open(path);
    if (!plugin.ok()) {
      set.refused.emplace_back(path, plugin.status());
      continue;
    }
    const std::string name = (*plugin)->name();
    if (set.plugins.count(name)) {
      set.refused.emplace_back(
          path, InvalidArgument("plugin_dir", "duplicate plugin name '" + name + "'"));
      continue;
    }
    set.plugins.emplace(name, std::move(*plugin));
  }
  return set;
}

}  // namespace servotune::plugin
