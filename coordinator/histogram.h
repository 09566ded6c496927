#pragma once
// A Prometheus histogram with fixed buckets, safe to observe from any thread.
#include <array>
#include <atomic>
#include <cstdint>
#include <sstream>
#include <string>

namespace umbra::coord {

class Histogram {
public:
    // Upper bounds in seconds: a 64-pixel tile takes from milliseconds to minutes.
    static constexpr std::array<double, 12> kBounds = {0.01, 0.025, 0.05, 0.1, 0.25, 0.5,
                                                       1,    2.5,   5,    10,  30,   120};
    void observe(double v) {
        for (size_t i = 0; i < kBounds.size(); ++i)
            if (v <= kBounds[i]) counts_[i]++;
        count_++;
        // Sum in microseconds keeps it an integer atomic.
        sum_micros_ += uint64_t(v > 0 ? v * 1e6 : 0);
    }
    // The family's lines: NAME_bucket{le=...}, NAME_sum, NAME_count.
    void write(std::ostream& out, const std::string& name, const std::string& help) const {
        out << "# HELP " << name << " " << help << "\n# TYPE " << name << " histogram\n";
        for (size_t i = 0; i < kBounds.size(); ++i)
            out << name << "_bucket{le=\"" << kBounds[i] << "\"} " << counts_[i] << "\n";
        out << name << "_bucket{le=\"+Inf\"} " << count_ << "\n";
        out << name << "_sum " << double(sum_micros_) * 1e-6 << "\n";
        out << name << "_count " << count_ << "\n";
    }

private:
    std::array<std::atomic<uint64_t>, kBounds.size()> counts_{};
    std::atomic<uint64_t> count_{0}, sum_micros_{0};
};

} // namespace umbra::coord
