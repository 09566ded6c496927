#pragma once
// Typed, validating access to a JSON document that remembers where each value came from, so
// every scene error can name the file, the JSON path (e.g. `objects[3].material.albedo`) and the
// problem. Reading a value is validating it: there are no silent defaults for bad input.
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "core/math/vec3.h"

namespace umbra {

class SceneError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class JsonNode {
public:
    JsonNode(const nlohmann::json& j, std::string path, const std::string& file)
        : j_(&j), path_(std::move(path)), file_(&file) {}

    [[noreturn]] void fail(const std::string& problem) const;
    const std::string& path() const { return path_; }
    const std::string& file() const { return *file_; }
    const nlohmann::json& raw() const { return *j_; }

    bool is_object() const { return j_->is_object(); }
    bool is_array() const { return j_->is_array(); }
    bool is_string() const { return j_->is_string(); }
    bool is_number() const { return j_->is_number(); }

    // Objects. `allow` rejects any key not listed (naming the closest allowed one).
    void expect_object() const;
    void allow(std::initializer_list<const char*> keys) const;
    bool has(const char* key) const;
    JsonNode at(const char* key) const; // required key
    std::optional<JsonNode> get(const char* key) const;

    // Arrays.
    void expect_array() const;
    size_t size() const;
    JsonNode operator[](size_t i) const;

    // Scalars, each checked for type, finiteness and range.
    double number(double lo = -1e30, double hi = 1e30) const;
    int integer(long long lo, long long hi) const;
    uint64_t uinteger() const;
    bool boolean() const;
    std::string string() const;
    Vec3 vec3() const;
    // A colour: [r, g, b] or one number for grey; every component within [lo, hi].
    Rgb color(double lo = 0, double hi = 1e30) const;

    // Convenience with defaults for optional keys.
    double number_or(const char* key, double fallback, double lo = -1e30, double hi = 1e30) const;
    int integer_or(const char* key, int fallback, long long lo, long long hi) const;
    Rgb color_or(const char* key, Rgb fallback, double lo = 0, double hi = 1e30) const;
    std::string string_or(const char* key, const std::string& fallback) const;
    bool boolean_or(const char* key, bool fallback) const;

private:
    const nlohmann::json* j_;
    std::string path_;
    const std::string* file_;
};

std::string json_type_name(const nlohmann::json& j);

} // namespace umbra
