#include "cli/progress.h"

#include <cstdio>
#include <unistd.h>

namespace umbra::cli {

Progress::Progress(std::string label, bool quiet, std::string unit)
    : label_(std::move(label)), unit_(std::move(unit)), quiet_(quiet), tty_(::isatty(2) != 0),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

void Progress::update(size_t done, size_t total) {
    if (quiet_ || total == 0) return;
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double frac = double(done) / double(total);
    if (tty_) {
        if (done != total && now - last_draw_ < std::chrono::milliseconds(100)) return;
        last_draw_ = now;
        drawn_ = true;
        constexpr int kWidth = 30;
        const int filled = int(frac * kWidth);
        char bar[kWidth + 1];
        for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
        bar[kWidth] = 0;
        const double eta = frac > 0 ? elapsed * (1 - frac) / frac : 0;
        std::fprintf(stderr, "\r%s [%s] %3d%%  %zu/%zu %s  %.1fs elapsed, ~%.1fs left ",
                     label_.c_str(), bar, int(frac * 100), done, total, unit_.c_str(), elapsed,
                     eta);
        std::fflush(stderr);
    } else {
        const int decile = int(frac * 10);
        if (decile == last_decile_) return;
        last_decile_ = decile;
        std::fprintf(stderr, "%s: %d%% (%zu/%zu %s, %.1fs)\n", label_.c_str(), decile * 10, done,
                     total, unit_.c_str(), elapsed);
    }
}

void Progress::finish() {
    if (!quiet_ && tty_ && drawn_) std::fprintf(stderr, "\n");
    drawn_ = false;
    last_decile_ = -1;
    start_ = std::chrono::steady_clock::now();
}

void Progress::set_label(std::string label) {
    label_ = std::move(label);
}

} // namespace umbra::cli
