// RAII owners of the SQLite C API's handles for the SQLite job store: the connection, a cached
// prepared statement, and one use of a statement (its bindings dropped and the statement reset
// when the use ends). Close to the C API, in the manner of the bus's DDS entities.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>

namespace servotune::server::sqlite {

// The connection, closed after every statement declared after it is finalized.
class Connection {
 public:
  Connection() = default;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection() { sqlite3_close_v2(db_); }
  sqlite3** out() { return &db_; }
  operator sqlite3*() const { return db_; }  // NOLINT: reads like the C API

 private:
  sqlite3* db_ = nullptr;
};

// One prepared statement, finalized with its owner.
class Statement {
 public:
  Statement() = default;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement() { sqlite3_finalize(stmt_); }

  int Prepare(sqlite3* db, const char* sql) {
    return sqlite3_prepare_v3(db, sql, -1, SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr);
  }
  sqlite3_stmt* get() const { return stmt_; }

 private:
  sqlite3_stmt* stmt_ = nullptr;
};

// Resets a cached statement and drops its bindings when a use ends, so bound buffers (which are
// bound SQLITE_STATIC, without a copy) are never referenced after the call that owns them returns.
class StatementUse {
 public:
  explicit StatementUse(const Statement& s) : stmt_(s.get()) {}
  StatementUse(const StatementUse&) = delete;
  StatementUse& operator=(const StatementUse&) = delete;
  ~StatementUse() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  sqlite3_stmt* get() const { return stmt_; }

  // An empty view may have no data pointer, which SQLite would bind as NULL: it is bound as ''.
  int Text(int i, std::string_view s) {
    const char* text = s.data() != nullptr ? s.data() : "";
    return sqlite3_bind_text64(stmt_, i, text, s.size(), SQLITE_STATIC, SQLITE_UTF8);
  }
  // A zero-length blob is bound as x'' (sqlite3_bind_blob with no bytes would bind NULL).
  int Blob(int i, std::string_view b) {
    if (b.empty()) return sqlite3_bind_zeroblob(stmt_, i, 0);
    return sqlite3_bind_blob64(stmt_, i, b.data(), b.size(), SQLITE_STATIC);
  }
  int Int(int i, int64_t v) { return sqlite3_bind_int64(stmt_, i, v); }

 private:
  sqlite3_stmt* stmt_;
};

inline std::string ColumnBytes(sqlite3_stmt* stmt, int i) {
  const void* data = sqlite3_column_blob(stmt, i);
  const int size = sqlite3_column_bytes(stmt, i);
  if (data == nullptr || size <= 0) return {};
  return std::string(static_cast<const char*>(data), static_cast<size_t>(size));
}

inline std::string ColumnText(sqlite3_stmt* stmt, int i) {
  const unsigned char* text = sqlite3_column_text(stmt, i);
  const int size = sqlite3_column_bytes(stmt, i);
  if (text == nullptr || size <= 0) return {};
  return std::string(reinterpret_cast<const char*>(text), static_cast<size_t>(size));
}

}  // namespace servotune::server::sqlite
