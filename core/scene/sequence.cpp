#include "core/scene/sequence.h"

#include <cstdio>
#include <functional>
#include <vector>

#include "core/scene/json_node.h"

namespace umbra {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& file, const std::string& path, const std::string& what) {
    throw SceneError(file + ": " + (path.empty() ? "(top level)" : path) + ": " + what);
}

// a + (b - a) t over identical structures.
json lerp_json(const json& a, const json& b, double t, const std::string& file,
               const std::string& path) {
    if (a.is_number() && b.is_number()) {
        const double x = a.get<double>(), y = b.get<double>();
        if (t == 0) return a;
        if (t == 1) return b;
        return x + (y - x) * t;
    }
    if (a.is_boolean() && b.is_boolean())
        // Visibility and switches are held: a keyframe's value lasts until the next one's frame.
        return t < 1 ? a : b;
    if (a.type() != b.type())
        fail(file, path,
             "keyframe values differ in structure (" + json_type_name(a) + " vs " +
                 json_type_name(b) + ")");
    if (a.is_array()) {
        if (a.size() != b.size())
            fail(file, path,
                 "keyframe values differ in length (" + std::to_string(a.size()) + " vs " +
                     std::to_string(b.size()) + ")");
        json out = json::array();
        for (size_t i = 0; i < a.size(); ++i)
            out.push_back(lerp_json(a[i], b[i], t, file, path + "[" + std::to_string(i) + "]"));
        return out;
    }
    if (a.is_object()) {
        if (a.size() != b.size()) fail(file, path, "keyframe values have different keys");
        json out = json::object();
        for (auto it = a.begin(); it != a.end(); ++it) {
            if (!b.contains(it.key()))
                fail(file, path, "key '" + it.key() + "' is missing in a later keyframe");
            out[it.key()] = lerp_json(it.value(), b.at(it.key()), t, file,
                                      path.empty() ? it.key() : path + "." + it.key());
        }
        return out;
    }
    if (a != b) fail(file, path, "keyframe values differ (" + a.dump() + " vs " + b.dump() + ")");
    return a;
}

bool is_keyframed(const json& j) {
    return j.is_object() && j.size() == 1 && j.contains("keyframes");
}

json resolve_at(const json& j, double frame, const std::string& file, const std::string& path) {
    if (is_keyframed(j)) {
        // Tasks are cut from the first frame's resolution, crop and samples; animating them
        // would make frames disagree with their tasks.
        if (path == "render" || path.rfind("render.", 0) == 0)
            fail(file, path, "render settings cannot be keyframed");
        const json& keys = j.at("keyframes");
        const std::string kpath = path.empty() ? "keyframes" : path + ".keyframes";
        if (!keys.is_array() || keys.empty())
            fail(file, kpath, "expected a non-empty array of {\"frame\": F, \"value\": V}");
        // Frames may fall between frames: an exporter writes motion at sub-frame times.
        std::vector<std::pair<double, const json*>> ks;
        for (size_t i = 0; i < keys.size(); ++i) {
            const std::string p = kpath + "[" + std::to_string(i) + "]";
            const JsonNode k(keys[i], p, file);
            k.expect_object();
            k.allow({"frame", "value"});
            const double f = k.at("frame").number(-1000000, 1000000);
            if (!ks.empty() && f <= ks.back().first)
                k.at("frame").fail("keyframes must be in increasing frame order");
            const json& v = keys[i].at("value");
            if (v.is_object() || v.is_array()) {
                // Nested keyframes would be ambiguous; refuse them where they are.
                std::function<void(const json&, const std::string&)> check =
                    [&](const json& x, const std::string& xp) {
                        if (is_keyframed(x)) fail(file, xp, "keyframes cannot be nested");
                        if (x.is_object())
                            for (auto it = x.begin(); it != x.end(); ++it)
                                check(it.value(), xp + "." + it.key());
                        else if (x.is_array())
                            for (size_t n = 0; n < x.size(); ++n)
                                check(x[n], xp + "[" + std::to_string(n) + "]");
                    };
                check(v, p + ".value");
            }
            ks.push_back({f, &v});
        }
        // Every pair of neighbours must agree in structure, whatever frame is asked for, so a
        // mistake shows on the first frame rendered rather than half-way through a sequence.
        for (size_t i = 0; i + 1 < ks.size(); ++i)
            lerp_json(*ks[i].second, *ks[i + 1].second, 0.5, file,
                      kpath + "[" + std::to_string(i + 1) + "].value");
        if (frame <= ks.front().first) return *ks.front().second;
        if (frame >= ks.back().first) return *ks.back().second;
        size_t i = 0;
        while (ks[i + 1].first < frame) ++i;
        const double t = (frame - ks[i].first) / (ks[i + 1].first - ks[i].first);
        return lerp_json(*ks[i].second, *ks[i + 1].second, t, file, kpath);
    }
    if (j.is_object()) {
        json out = json::object();
        for (auto it = j.begin(); it != j.end(); ++it)
            out[it.key()] = resolve_at(it.value(), frame, file,
                                       path.empty() ? it.key() : path + "." + it.key());
        return out;
    }
    if (j.is_array()) {
        json out = json::array();
        for (size_t i = 0; i < j.size(); ++i)
            out.push_back(resolve_at(j[i], frame, file, path + "[" + std::to_string(i) + "]"));
        return out;
    }
    return j;
}

} // namespace

bool has_frame_pattern(const std::string& s) {
    return s.find('#') != std::string::npos;
}

std::string expand_frame_pattern(const std::string& pattern, int frame) {
    std::string out;
    for (size_t i = 0; i < pattern.size();) {
        if (pattern[i] != '#') {
            out += pattern[i++];
            continue;
        }
        size_t n = 0;
        while (i + n < pattern.size() && pattern[i + n] == '#') ++n;
        char buf[32];
        if (frame < 0)
            std::snprintf(buf, sizeof buf, "-%0*d", int(n), -frame);
        else
            std::snprintf(buf, sizeof buf, "%0*d", int(n), frame);
        out += buf;
        i += n;
    }
    return out;
}

FrameRange read_frame_range(const json& doc, const std::string& file) {
    FrameRange r;
    if (!doc.is_object() || !doc.contains("render") || !doc.at("render").is_object() ||
        !doc.at("render").contains("frames"))
        return r;
    const JsonNode n(doc.at("render").at("frames"), "render.frames", file);
    if (!n.is_array() || n.size() != 2) n.fail("expected [first, last]");
    r.first = n[0].integer(-1000000, 1000000);
    r.last = n[1].integer(r.first, 1000000);
    r.declared = true;
    if (doc.at("render").contains("frame_step"))
        r.step = JsonNode(doc.at("render").at("frame_step"), "render.frame_step", file)
                     .integer(1, 1000000);
    return r;
}

json resolve_keyframes(const json& doc, double frame, const std::string& file) {
    return resolve_at(doc, frame, file, "");
}

} // namespace umbra
