#include "servotune/sdk/plugin_support.h"

#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>

namespace servotune::plugin {

void Context::Report(double progress, int64_t iteration, double objective,
                     std::string_view message) const {
  if (progress_ == nullptr || progress_->report == nullptr) return;
  std::string text(message);
  progress_->report(progress_->context, progress, iteration, objective, text.c_str());
}

bool Context::cancelled() const {
  return cancel_ != nullptr && cancel_->is_cancelled != nullptr &&
         cancel_->is_cancelled(cancel_->context) != 0;
}

namespace internal {
namespace {
char* CopyString(const std::string& s) {
  char* p = static_cast<char*>(std::malloc(s.size() + 1));
  if (p != nullptr) std::memcpy(p, s.c_str(), s.size() + 1);
  return p;
}
}  // namespace

void Fill(servotune_run_output* out, const Status& status) {
  out->code = static_cast<int32_t>(status.code());
  out->result = nullptr;
  out->result_size = 0;
  out->message = CopyString(status.message());
  out->field = CopyString(status.field());
}

void FillResult(servotune_run_output* out, const std::string& bytes) {
  out->code = 0;
  out->message = nullptr;
  out->field = nullptr;
  out->result_size = bytes.size();
  out->result = static_cast<uint8_t*>(std::malloc(bytes.empty() ? 1 : bytes.size()));
  if (out->result == nullptr) {
    Fill(out, {StatusCode::kInternal, "out of memory for the result"});
    return;
  }
  if (!bytes.empty()) std::memcpy(out->result, bytes.data(), bytes.size());
}

void ReleaseOutput(servotune_run_output* out) {
  std::free(out->result);
  std::free(out->message);
  std::free(out->field);
  out->result = nullptr;
  out->message = nullptr;
  out->field = nullptr;
  out->result_size = 0;
}

Status CurrentExceptionStatus() {
  try {
    throw;
  } catch (const std::bad_alloc&) {
    return {StatusCode::kInternal, "out of memory"};
  } catch (const std::exception& e) {
    return {StatusCode::kInternal, std::string("exception: ") + e.what()};
  } catch (...) {
    return {StatusCode::kInternal, "unknown exception"};
  }
}
}  // namespace internal

}  // namespace servotune::plugin
