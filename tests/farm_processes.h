#pragma once
// Real farm processes for the integration tests: children with their output in a log, killed
// politely or not, and the file and EXR checks those tests share.
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <gtest/gtest.h>
#include <optional>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "core/io/exr_io.h"

namespace umbra::test {

// A child process, sent SIGTERM (then SIGKILL) when it goes out of scope.
class Process {
public:
    Process(std::vector<std::string> argv, const std::string& log) {
        pid_ = ::fork();
        if (pid_ == 0) {
            std::FILE* f = std::fopen(log.c_str(), "w");
            if (f) ::dup2(fileno(f), 1), ::dup2(fileno(f), 2);
            std::vector<char*> args;
            for (auto& a : argv) args.push_back(a.data());
            args.push_back(nullptr);
            ::execv(args[0], args.data());
            ::_exit(127);
        }
    }
    ~Process() { stop(); }
    Process(const Process&) = delete;
    Process& operator=(const Process&) = delete;
    pid_t pid() const { return pid_; }
    // SIGKILL: no chance to hand anything back, as when a machine dies.
    void kill_hard() {
        if (pid_ <= 0) return;
        ::kill(pid_, SIGKILL);
        int st = 0;
        ::waitpid(pid_, &st, 0);
        pid_ = 0;
        status_ = -1;
    }
    // Exit status if it has ended by itself within `seconds`, else nullopt (still running).
    std::optional<int> wait_exit(double seconds) {
        const auto until =
            std::chrono::steady_clock::now() + std::chrono::milliseconds(int64_t(seconds * 1000));
        int st = 0;
        while (pid_ > 0 && std::chrono::steady_clock::now() < until) {
            if (::waitpid(pid_, &st, WNOHANG) == pid_) {
                pid_ = 0;
                return status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        if (pid_ <= 0) return status_;
        return std::nullopt;
    }
    // SIGTERM, then waits up to `seconds`; returns the exit status (-1 if it had to be killed).
    int stop(double seconds = 10) {
        if (pid_ <= 0) return status_;
        ::kill(pid_, SIGTERM);
        const auto until =
            std::chrono::steady_clock::now() + std::chrono::milliseconds(int64_t(seconds * 1000));
        int st = 0;
        while (std::chrono::steady_clock::now() < until) {
            if (::waitpid(pid_, &st, WNOHANG) == pid_) {
                pid_ = 0;
                return status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &st, 0);
        pid_ = 0;
        return status_ = -1;
    }

private:
    pid_t pid_ = -1;
    int status_ = -1;
};

inline std::string wait_for_file(const std::string& path, double seconds) {
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(int64_t(seconds * 1000));
    while (std::chrono::steady_clock::now() < until) {
        std::ifstream in(path);
        std::string s;
        if (in >> s) return s;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return "";
}

inline void expect_identical_exr(const std::string& a, const std::string& b) {
    const auto pa = read_exr(a), pb = read_exr(b);
    ASSERT_EQ(pa.size(), pb.size()) << a << " vs " << b;
    for (size_t i = 0; i < pa.size(); ++i) {
        EXPECT_EQ(pa[i].name, pb[i].name);
        EXPECT_EQ(pa[i].image.channel_names, pb[i].image.channel_names);
        ASSERT_EQ(pa[i].image.data.size(), pb[i].image.data.size());
        // Bit-identical: compare the bytes, not within a tolerance.
        EXPECT_EQ(0, std::memcmp(pa[i].image.data.data(), pb[i].image.data.data(),
                                 pa[i].image.data.size() * sizeof(float)))
            << "part " << pa[i].name << " of " << a << " differs from " << b;
    }
}

// The whole text of a file ("" if missing).
inline std::string read_text(const std::string& path) {
    std::ifstream in(path);
    return std::string((std::istreambuf_iterator<char>(in)), {});
}

// Polls `pred` every 50 ms for up to `seconds`.
template <class Pred> bool eventually(double seconds, Pred pred) {
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::milliseconds(int64_t(seconds * 1000));
    while (std::chrono::steady_clock::now() < until) {
        if (pred()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return pred();
}

} // namespace umbra::test
