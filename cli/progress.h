#pragma once
// Progress reporting: a redrawn bar on a terminal, plain lines otherwise (logs, CI).
#include <chrono>
#include <cstddef>
#include <string>

namespace umbra::cli {

class Progress {
public:
    // `unit` names what is counted ("tiles", "tasks").
    Progress(std::string label, bool quiet, std::string unit = "tiles");
    void update(size_t done, size_t total);
    // Ends the current bar (a no-op if nothing was drawn since); the next update starts anew.
    void finish();
    void set_label(std::string label);

private:
    std::string label_, unit_;
    bool quiet_, tty_;
    bool drawn_ = false;
    int last_decile_ = -1;
    std::chrono::steady_clock::time_point start_, last_draw_;
};

} // namespace umbra::cli
