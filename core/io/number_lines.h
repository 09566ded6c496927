#pragma once
// The text formats of instance lists and curves (docs/scene-format.md): a header line
// "<magic> 1", then records of whitespace-separated numbers, one per line; '#' starts a comment
// line and blank lines are skipped. One reader for both, so both refuse bad bytes alike.
#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace umbra {

struct NumberLinesLimits {
    size_t max_numbers_per_line = 4096;
    size_t max_records = size_t(1) << 26;
};

// Calls `record(line_number, numbers)` for each record of `text`. Throws std::runtime_error
// "NAME:LINE: problem" (the problem bounded in length) for a missing or wrong header, a token
// that is not a finite number, a line over the limit, too many records, or whatever `record`
// throws as std::invalid_argument (its message is the problem).
void read_number_lines(std::string_view text, const std::string& name, std::string_view magic,
                       const NumberLinesLimits& limits,
                       const std::function<void(size_t, const std::vector<float>&)>& record);

// The whole file as text, or std::runtime_error naming it (missing, unreadable, over max_bytes).
std::string read_text_file(const std::string& path, size_t max_bytes);

} // namespace umbra
