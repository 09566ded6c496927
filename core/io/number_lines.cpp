#include "core/io/number_lines.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "core/util/bounded_text.h"

namespace umbra {
namespace {

bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\r';
}

// In quotes and bounded. (Built by appending: GCC 12 warns falsely on "'" + std::string.)
std::string quoted(std::string_view text) {
    std::string q(1, '\'');
    q += bound_text(std::string(text), 40);
    q += '\'';
    return q;
}

[[noreturn]] void fail(const std::string& name, size_t line, const std::string& problem) {
    throw std::runtime_error(name + ":" + std::to_string(line) + ": " + problem);
}

} // namespace

void read_number_lines(std::string_view text, const std::string& name, std::string_view magic,
                       const NumberLinesLimits& limits,
                       const std::function<void(size_t, const std::vector<float>&)>& record) {
    std::vector<float> numbers;
    size_t line_no = 0, records = 0;
    bool header = false;
    size_t pos = 0;
    while (pos < text.size()) {
        size_t end = text.find('\n', pos);
        if (end == std::string_view::npos) end = text.size();
        const std::string_view line = text.substr(pos, end - pos);
        pos = end + 1;
        ++line_no;
        size_t i = 0;
        while (i < line.size() && is_space(line[i])) ++i;
        if (i == line.size() || line[i] == '#') continue;
        if (!header) {
            const std::string expected = std::string(magic) + " 1";
            std::string_view h = line.substr(i);
            while (!h.empty() && is_space(h.back())) h.remove_suffix(1);
            if (h != expected)
                fail(name, line_no,
                     "expected the header " + quoted(expected) + ", found " + quoted(h));
            header = true;
            continue;
        }
        numbers.clear();
        while (i < line.size()) {
            while (i < line.size() && is_space(line[i])) ++i;
            if (i == line.size()) break;
            size_t j = i;
            while (j < line.size() && !is_space(line[j])) ++j;
            const std::string_view token = line.substr(i, j - i);
            float v = 0;
            const char* first = token.data();
            if (!token.empty() && token[0] == '+') ++first; // from_chars refuses a plus sign
            const auto [ptr, ec] = std::from_chars(first, token.data() + token.size(), v);
            if (ec != std::errc() || ptr != token.data() + token.size() || !std::isfinite(v))
                fail(name, line_no, quoted(token) + " is not a finite number");
            if (numbers.size() == limits.max_numbers_per_line)
                fail(name, line_no,
                     "more than " + std::to_string(limits.max_numbers_per_line) +
                         " numbers on one line");
            numbers.push_back(v);
            i = j;
        }
        if (++records > limits.max_records)
            fail(name, line_no, "more than " + std::to_string(limits.max_records) + " records");
        try {
            record(line_no, numbers);
        } catch (const std::invalid_argument& e) {
            fail(name, line_no, e.what());
        }
    }
    if (!header)
        fail(name, line_no, "empty file: expected the header " + quoted(std::string(magic) + " 1"));
}

std::string read_text_file(const std::string& path, size_t max_bytes) {
    std::ifstream f(path, std::ios::binary | std::ios::ate);
    if (!f) throw std::runtime_error(path + ": cannot open");
    const std::streamoff size = f.tellg();
    if (size < 0) throw std::runtime_error(path + ": cannot read");
    if (size_t(size) > max_bytes)
        throw std::runtime_error(path + ": " + std::to_string(size) + " bytes, more than the " +
                                 std::to_string(max_bytes) + " allowed");
    std::string text(size_t(size), '\0');
    f.seekg(0);
    if (!f.read(text.data(), size)) throw std::runtime_error(path + ": cannot read");
    return text;
}

} // namespace umbra
