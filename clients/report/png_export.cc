// `servotune report --png DIR` (report.h): the page in headless Chromium, each drawn figure
// rendered by the plotting library to PNG (Plotly.toImage) and written as DIR/<figure id>.png.
#include <filesystem>
#include <fstream>

#include "headless_chromium.h"
#include "json_text.h"
#include "servotune/report/report.h"
#include "servotune/sdk/text.h"

namespace servotune::report {
namespace {

const google::protobuf::Value* Member(const google::protobuf::Struct& s, const char* name) {
  const auto it = s.fields().find(name);
  return it == s.fields().end() ? nullptr : &it->second;
}

// Runtime.evaluate of a promise-valued expression; its value (by value).
StatusOr<google::protobuf::Value> Evaluate(HeadlessChromium* browser, const std::string& session,
                                           const std::string& expression) {
  StatusOr<google::protobuf::Struct> reply =
      browser->Call("Runtime.evaluate",
                    "{\"expression\":" + JsonString(expression) +
                        ",\"awaitPromise\":true,\"returnByValue\":true}",
                    session);
  if (!reply.ok()) return reply.status();
  if (const google::protobuf::Value* exception = Member(*reply, "exceptionDetails")) {
    const google::protobuf::Value* text = Member(exception->struct_value(), "text");
    return Status(StatusCode::kFailed,
                  "the page failed: " + (text ? text->string_value() : std::string("exception")));
  }
  const google::protobuf::Value* result = Member(*reply, "result");
  const google::protobuf::Value* value = result ? Member(result->struct_value(), "value") : nullptr;
  if (value == nullptr) return Status(StatusCode::kFailed, "the page returned nothing");
  return *value;
}

StatusOr<std::string> Base64Decode(std::string_view text) {
  std::string out;
  out.reserve(text.size() / 4 * 3);
  unsigned buffer = 0;
  int bits = 0;
  for (char c : text) {
    int v;
    if (c >= 'A' && c <= 'Z')
      v = c - 'A';
    else if (c >= 'a' && c <= 'z')
      v = c - 'a' + 26;
    else if (c >= '0' && c <= '9')
      v = c - '0' + 52;
    else if (c == '+')
      v = 62;
    else if (c == '/')
      v = 63;
    else if (c == '=')
      break;
    else
      return Status(StatusCode::kInternal, "not base64");
    buffer = (buffer << 6) | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((buffer >> bits) & 0xff);
    }
  }
  return out;
}

// Waits (in the page) until every figure is drawn; returns the drawn figures' ids.
constexpr const char* kWaitForFigures = R"(new Promise((resolve, reject) => {
  const started = Date.now();
  const check = () => {
    const r = window.servotuneReport;
    if (r && r.ready) {
      if (r.errors.length) reject(new Error(r.errors.join("; ")));
      else resolve(r.figures.filter((f) => f.drawn).map((f) => f.id));
    } else if (Date.now() - started > 100000) {
      reject(new Error("the figures were not drawn in time"));
    } else {
      setTimeout(check, 50);
    }
  };
  check();
}))";

}  // namespace

StatusOr<std::vector<std::string>> WritePngs(const std::string& html_path, const std::string& dir,
                                             const PngOptions& options) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path page = fs::absolute(html_path, error);
  if (error || !fs::exists(page)) return InvalidArgument("--out", "no page at '" + html_path + "'");
  fs::create_directories(dir, error);
  if (error) return InvalidArgument("--png", "cannot create '" + dir + "': " + error.message());

  StatusOr<std::unique_ptr<HeadlessChromium>> browser =
      HeadlessChromium::Start(options.chromium, options.timeout_s);
  if (!browser.ok()) return browser.status();
  HeadlessChromium& b = **browser;
  StatusOr<google::protobuf::Struct> target =
      b.Call("Target.createTarget", "{\"url\":\"about:blank\"}");
  if (!target.ok()) return target.status();
  const google::protobuf::Value* target_id = Member(*target, "targetId");
  if (target_id == nullptr) return Status(StatusCode::kFailed, "chromium made no page");
  StatusOr<google::protobuf::Struct> attached =
      b.Call("Target.attachToTarget",
             "{\"targetId\":" + JsonString(target_id->string_value()) + ",\"flatten\":true}");
  if (!attached.ok()) return attached.status();
  const std::string session = Member(*attached, "sessionId")->string_value();
  if (auto s = b.Call("Page.enable", "", session); !s.ok()) return s.status();
  if (auto s =
          b.Call("Emulation.setDeviceMetricsOverride",
                 Format("{\"width\":%d,\"height\":%d,\"deviceScaleFactor\":1,\"mobile\":false}",
                        options.width + 100, options.height + 200),
                 session);
      !s.ok()) {
    return s.status();
  }
  if (auto s = b.Call("Page.navigate", "{\"url\":" + JsonString("file://" + page.string()) + "}",
                      session);
      !s.ok()) {
    return s.status();
  }
  if (Status s = b.WaitForEvent("Page.loadEventFired", session); !s.ok()) return s;
  StatusOr<google::protobuf::Value> ids = Evaluate(&b, session, kWaitForFigures);
  if (!ids.ok()) return ids.status();

  std::vector<std::string> written;
  for (const google::protobuf::Value& id : ids->list_value().values()) {
    StatusOr<google::protobuf::Value> url =
        Evaluate(&b, session,
                 Format("window.servotuneReport.toPng(%s, %d, %d)",
                        JsonString(id.string_value()).c_str(), options.width, options.height));
    if (!url.ok()) return url.status();
    const std::string& data = url->string_value();
    const std::size_t comma = data.find(',');
    if (data.rfind("data:image/png;base64,", 0) != 0 || comma == std::string::npos) {
      return Status(StatusCode::kFailed, "figure " + id.string_value() + " gave no PNG");
    }
    StatusOr<std::string> png = Base64Decode(std::string_view(data).substr(comma + 1));
    if (!png.ok()) return png.status();
    const std::string path = (fs::path(dir) / (id.string_value() + ".png")).string();
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out || !(out << *png) || !out.flush()) {
      return InvalidArgument("--png", "cannot write '" + path + "'");
    }
    written.push_back(path);
  }
  return written;
}

}  // namespace servotune::report
