#include "coordinator/sqlite_db.h"

namespace umbra::coord {

Statement::Statement(sqlite3* db, const char* sql, sqlite3_stmt* cached, bool* in_use)
    : db_(db), st_(cached), sql_(sql), in_use_(in_use) {
    if (st_) {
        *in_use_ = true;
        return;
    }
    in_use_ = nullptr;
    if (sqlite3_prepare_v2(db, sql, -1, &st_, nullptr) != SQLITE_OK)
        throw DbError(std::string("sqlite: ") + sqlite3_errmsg(db) + " in: " + sql_);
}
Statement::~Statement() {
    if (in_use_) {
        sqlite3_reset(st_);
        sqlite3_clear_bindings(st_);
        *in_use_ = false;
    } else {
        sqlite3_finalize(st_);
    }
}

Statement Database::prepare(const char* sql) {
    Cached& c = cache_[sql];
    if (c.in_use) return Statement(db_, sql); // the same SQL nested: a private copy
    if (!c.st &&
        sqlite3_prepare_v3(db_, sql, -1, SQLITE_PREPARE_PERSISTENT, &c.st, nullptr) != SQLITE_OK)
        throw DbError(std::string("sqlite: ") + sqlite3_errmsg(db_) + " in: " + sql);
    return Statement(db_, sql, c.st, &c.in_use);
}

Statement& Statement::bind(int i, int64_t v) {
    sqlite3_bind_int64(st_, i, v);
    return *this;
}
Statement& Statement::bind(int i, double v) {
    sqlite3_bind_double(st_, i, v);
    return *this;
}
Statement& Statement::bind(int i, const std::string& v) {
    sqlite3_bind_text(st_, i, v.data(), int(v.size()), SQLITE_TRANSIENT);
    return *this;
}
Statement& Statement::bind_blob(int i, const std::string& v) {
    sqlite3_bind_blob(st_, i, v.data(), int(v.size()), SQLITE_TRANSIENT);
    return *this;
}

bool Statement::step() {
    const int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw DbError(std::string("sqlite: ") + sqlite3_errmsg(db_) + " in: " + sql_);
}
void Statement::run() {
    while (step()) {
    }
}
void Statement::reset() {
    sqlite3_reset(st_);
    sqlite3_clear_bindings(st_);
}
int64_t Statement::i64(int c) const {
    return sqlite3_column_int64(st_, c);
}
double Statement::f64(int c) const {
    return sqlite3_column_double(st_, c);
}
std::string Statement::text(int c) const {
    const void* p = sqlite3_column_blob(st_, c);
    const int n = sqlite3_column_bytes(st_, c);
    return p ? std::string(static_cast<const char*>(p), size_t(n)) : std::string();
}
bool Statement::is_null(int c) const {
    return sqlite3_column_type(st_, c) == SQLITE_NULL;
}

Database::Database(const std::string& path) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
        SQLITE_OK) {
        const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
        sqlite3_close(db_);
        throw DbError(path + ": cannot open the store: " + msg);
    }
    sqlite3_busy_timeout(db_, 5000);
    // WAL: readers never block the writer, and a crash loses at most the last transaction
    // that had not reached the log (NORMAL syncs the log at checkpoints).
    exec("PRAGMA journal_mode=WAL");
    exec("PRAGMA synchronous=NORMAL");
    exec("PRAGMA foreign_keys=ON");
}
Database::~Database() {
    for (auto& [sql, c] : cache_) sqlite3_finalize(c.st);
    sqlite3_close(db_);
}

void Database::exec(const char* sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
        const std::string msg = err ? err : "unknown error";
        sqlite3_free(err);
        throw DbError("sqlite: " + msg + " in: " + sql);
    }
}

} // namespace umbra::coord
