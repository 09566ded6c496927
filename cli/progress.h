#pragma once
// Progress reporting: a redrawn bar on a terminal, plain lines otherwise (logs, CI).
#include <chrono>
#include <cstddef>
#include <string>

namespace umbra::cli {

class Progress {
public:
    Progress(std::string label, bool quiet);
    void update(size_t done, size_t total);
    void finish();

private:
    std::string label_;
    bool quiet_, tty_;
    int last_decile_ = -1;
    std::chrono::steady_clock::time_point start_, last_draw_;
};

} // namespace umbra::cli
