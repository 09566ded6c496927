#pragma once
// Real farm processes for the integration tests: children with their output in a log, killed
// politely or not, and the file, log, job-note and EXR checks the farm tests share.
#include <arpa/inet.h>
#include <chrono>
#include <csignal>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <map>
#include <memory>
#include <netinet/in.h>
#include <optional>
#include <regex>
#include <string>
#include <sys/socket.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "core/io/exr_io.h"
#include "umbra/v1/jobs.pb.h"

namespace umbra::test {

// A child process, sent SIGTERM (then SIGKILL) when it goes out of scope. `env` is added to
// the child's environment only: a test that stops half-way leaves nothing set for the next.
class Process {
public:
    Process(std::vector<std::string> argv, const std::string& log,
            const std::map<std::string, std::string>& env = {}) {
        std::vector<char*> args;
        for (auto& a : argv) args.push_back(a.data());
        args.push_back(nullptr);
        std::vector<std::string> vars;
        for (char** e = environ; *e; ++e) {
            const std::string var = *e;
            if (!env.count(var.substr(0, var.find('=')))) vars.push_back(var);
        }
        for (const auto& [name, value] : env) vars.push_back(name + "=" + value);
        std::vector<char*> envp;
        for (auto& v : vars) envp.push_back(v.data());
        envp.push_back(nullptr);
        pid_ = ::fork();
        if (pid_ == 0) {
            std::FILE* f = std::fopen(log.c_str(), "w");
            if (f) ::dup2(fileno(f), 1), ::dup2(fileno(f), 2);
            ::execve(args[0], args.data(), envp.data());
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

// The whole contents of a file, byte for byte ("" if missing).
inline std::string read_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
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

// Regular files under `path` (0 if it does not exist).
inline int count_files(const std::string& path) {
    int n = 0;
    std::error_code ec;
    for (auto it = std::filesystem::recursive_directory_iterator(path, ec);
         !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec))
        n += it->is_regular_file() ? 1 : 0;
    return n;
}

inline bool has_note(const v1::JobStatus& st, const std::string& part) {
    for (const std::string& n : st.notes())
        if (n.find(part) != std::string::npos) return true;
    return false;
}

inline std::string all_notes(const v1::JobStatus& st) {
    std::string s;
    for (const std::string& n : st.notes()) s += "\n  " + n;
    return s;
}

// A loopback port nothing listens on right now (for a coordinator that must come back on the
// same port, or an --http or --health address).
inline int free_port() {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t n = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
    ::close(fd);
    return ntohs(a.sin_port);
}

// How many times each task id appears in `text` as the first group of `line` (a worker's
// "task N started" lines, say).
inline std::map<long long, int> count_task_lines(const std::string& text, const std::regex& line) {
    std::map<long long, int> n;
    for (std::sregex_iterator it(text.begin(), text.end(), line), end; it != end; ++it)
        n[std::stoll((*it)[1])]++;
    return n;
}

// The "time" of a --log-json line ("2024-05-01T12:00:00.123Z", UTC, milliseconds) as Unix
// seconds; nullopt if it is not one.
inline std::optional<double> log_time_unix(const std::string& iso) {
    std::tm tm{};
    int ms = 0;
    if (std::sscanf(iso.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d.%3dZ", &tm.tm_year, &tm.tm_mon,
                    &tm.tm_mday, &tm.tm_hour, &tm.tm_min, &tm.tm_sec, &ms) != 7)
        return std::nullopt;
    tm.tm_year -= 1900;
    tm.tm_mon -= 1;
    return double(::timegm(&tm)) + ms / 1000.0;
}

#if defined(UMBRA_COORDINATOR) && defined(UMBRA_WORKER) && defined(UMBRA_VALIDATE)
// A coordinator (the validator child on) and `workers` one-thread workers on loopback, their
// logs and data in `dir`; `target` is the coordinator's address once it listens ("" if it did
// not start).
struct LoopbackFarm {
    LoopbackFarm(const std::string& dir, int workers) {
        coordinator = std::make_unique<Process>(
            std::vector<std::string>{UMBRA_COORDINATOR, "--listen", "127.0.0.1:0", "--port-file",
                                     dir + "/port", "--data", dir + "/data", "--output-root",
                                     dir + "/out", "--validator", UMBRA_VALIDATE},
            dir + "/coordinator.log");
        const std::string port = wait_for_file(dir + "/port", 20);
        if (port.empty()) return;
        target = "127.0.0.1:" + port;
        for (int i = 1; i <= workers; ++i) {
            const std::string name = "w" + std::to_string(i);
            this->workers.push_back(std::make_unique<Process>(
                std::vector<std::string>{UMBRA_WORKER, "--coordinator", target, "--threads", "1",
                                         "--cache", dir + "/cache-" + name, "--name", name},
                dir + "/" + name + ".log"));
        }
    }
    std::unique_ptr<Process> coordinator;
    std::vector<std::unique_ptr<Process>> workers;
    std::string target;
};
#endif

} // namespace umbra::test
