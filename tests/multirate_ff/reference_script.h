// The independent numpy/scipy reference (multirate_ff_reference.py) run from a test, and the
// requests of the bundled examples.
#pragma once

#include <unistd.h>

#include <Eigen/Dense>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "servotune/sdk/json.h"
#include "servotune/sdk/real_matrix.h"
#include "servotune/v1/multirate_ff.pb.h"

namespace servotune::multirate_ff::testing {

// The script's output lines, split into words; nullopt when it could not run.
inline std::optional<std::vector<std::vector<std::string>>> RunReference(const std::string& args) {
  const std::string command = "/usr/bin/python3 " + std::string(SERVOTUNE_SOURCE_DIR) +
                              "/tests/multirate_ff/multirate_ff_reference.py " + args;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return std::nullopt;
  std::string text;
  char buffer[1 << 14];
  for (size_t got; (got = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;)
    text.append(buffer, got);
  if (pclose(pipe) != 0) return std::nullopt;
  std::vector<std::vector<std::string>> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string word; words >> word;) w.push_back(word);
    if (!w.empty()) lines.push_back(std::move(w));
  }
  return lines;
}

// A matrix written one row per line to a fresh file under $TMPDIR (removed by the caller).
inline std::string WriteRows(const Eigen::MatrixXd& m) {
  const char* dir = std::getenv("TMPDIR");
  std::string path = std::string(dir ? dir : "/tmp") + "/multirate_ff_u_XXXXXX";
  const int fd = mkstemp(path.data());
  if (fd < 0) return {};
  close(fd);
  std::ofstream out(path);
  out.precision(17);
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) out << (c ? " " : "") << m(r, c);
    out << "\n";
  }
  return path;
}

inline Eigen::MatrixXd Matrix(const v1::RealMatrix& m) {
  auto read = ReadRealMatrix(m, "matrix");
  return read.ok() ? *read : Eigen::MatrixXd();
}

inline v1::MultirateFfRequest Example(const std::string& name) {
  v1::MultirateFfRequest request;
  const Status s =
      ReadJsonFile(std::string(SERVOTUNE_SOURCE_DIR) + "/deploy/examples/" + name, &request);
  if (!s.ok()) std::fprintf(stderr, "%s\n", s.ToString().c_str());
  return request;
}

}  // namespace servotune::multirate_ff::testing
