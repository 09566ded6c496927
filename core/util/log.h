#pragma once
// One log line per event on standard error, as "PROGRAM: message" for people or, with
// set_log_json(true), as one JSON object per line for log collectors (time, level, program,
// msg). Thread-safe; every line is flushed.
#include <string>

namespace umbra {

void set_log_program(const std::string& name); // "umbra-coordinator", "umbra-worker"
void set_log_json(bool json);

void log_info(const std::string& msg);
void log_warning(const std::string& msg);
void log_error(const std::string& msg);

// printf-style formatting into a std::string, for the messages above.
std::string strprintf(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

} // namespace umbra
