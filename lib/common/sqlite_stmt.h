// SqliteStmt: an owned prepared SQLite statement, finalized with its owner.
// Header-only; the user links SQLite (the monitor's recorder and the bags
// do). Thread safety: as the statement's connection.
#ifndef GAMATR_COMMON_SQLITE_STMT_H_
#define GAMATR_COMMON_SQLITE_STMT_H_

#include <sqlite3.h>

namespace gamatr {

struct SqliteStmt {
  sqlite3_stmt* s = nullptr;
  SqliteStmt() = default;
  SqliteStmt(const SqliteStmt&) = delete;
  SqliteStmt& operator=(const SqliteStmt&) = delete;
  ~SqliteStmt() { sqlite3_finalize(s); }
};

}  // namespace gamatr

#endif  // GAMATR_COMMON_SQLITE_STMT_H_
