#include "core/scene/instance_file.h"

#include <stdexcept>

#include "core/io/number_lines.h"

namespace umbra {

std::vector<Transform> parse_instance_file(std::string_view text, const std::string& name,
                                           size_t max_instances) {
    std::vector<Transform> out;
    NumberLinesLimits limits;
    limits.max_numbers_per_line = 12;
    limits.max_records = max_instances;
    read_number_lines(text, name, "umbra-instances", limits,
                      [&](size_t, const std::vector<float>& v) {
                          if (v.size() != 12)
                              throw std::invalid_argument(
                                  "an instance is 12 numbers (the top three rows of a row-major "
                                  "matrix); this line has " +
                                  std::to_string(v.size()));
                          Mat4 m;
                          for (int i = 0; i < 12; ++i) m.m[size_t(i)] = v[size_t(i)];
                          try {
                              out.emplace_back(m);
                          } catch (const std::invalid_argument&) {
                              throw std::invalid_argument("the matrix is singular");
                          }
                      });
    if (out.empty()) throw std::runtime_error(name + ": no instances");
    return out;
}

std::vector<Transform> load_instance_file(const std::string& path, size_t max_instances) {
    // 12 numbers of up to ~16 characters each per instance.
    return parse_instance_file(read_text_file(path, max_instances * 200 + 4096), path,
                               max_instances);
}

} // namespace umbra
