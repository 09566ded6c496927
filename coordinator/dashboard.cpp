// The dashboard's data: jobs with progress, each frame's tiles and their state (the page draws
// the tile map from it), workers, and PNG previews of written frames and their layers.
#include <filesystem>
#include <fstream>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <sstream>

#include "coordinator/http_context.h"
#include "coordinator/http_routes.h"
#include "coordinator/job_paths.h"
#include "core/io/exr_io.h"
#include "core/io/png_io.h"
#include "proto/wire/spec_convert.h"

namespace umbra::coord {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* tile_state_label(TaskState s) {
    switch (s) {
    case TaskState::Queued:
        return "queued";
    case TaskState::Leased:
        return "rendering";
    case TaskState::Done:
        return "done";
    case TaskState::Dropped:
        return "dropped";
    }
    return "unknown";
}

json job_json(const v1::JobStatus& j) {
    return {{"id", j.job_id()},
            {"state", wire::job_state_name(j.state())},
            {"scene", j.scene()},
            {"frames_done", j.frames_done()},
            {"frames_total", j.frames_total()},
            {"tasks_done", j.tasks_done()},
            {"tasks_total", j.tasks_total()},
            {"tasks_running", j.tasks_running()},
            {"error", j.error()},
            {"submitted", j.submitted_unix()}};
}

void send_json(httplib::Response& r, const json& j) {
    r.set_header("Cache-Control", "no-store");
    r.set_content(j.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

// The written EXR of a frame, or "" (with a reason in `why`).
std::string frame_file(HttpContext& c, const std::string& job, int frame, std::string* why) {
    const auto st = c.store.views.job_status(job, true);
    if (!st) return *why = "no such job", "";
    for (const v1::FrameStatus& f : st->frames())
        if (f.frame() == frame) {
            if (!f.written()) return *why = "frame not written yet", "";
            try {
                return path_inside(c.output_root, f.output(), "output");
            } catch (const std::exception& e) {
                return *why = e.what(), "";
            }
        }
    return *why = "no such frame", "";
}

int channel_ending(const Image& img, char c) {
    for (int i = 0; i < img.channels(); ++i) {
        const std::string& n = img.channel_names[size_t(i)];
        if (!n.empty() && n.back() == c && (n.size() == 1 || n[n.size() - 2] == '.')) return i;
    }
    return -1;
}

bool safe_component(const std::string& s) {
    if (s.empty() || s.size() > 200) return false;
    for (char ch : s)
        if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
            return false;
    return s != "." && s != "..";
}

} // namespace

void add_dashboard_routes(httplib::Server& server, HttpContext& c) {
    server.Get("/", [](const httplib::Request&, httplib::Response& r) {
        r.set_content(dashboard_html(), "text/html; charset=utf-8");
    });
    server.Get("/api/jobs", [&c](const httplib::Request&, httplib::Response& r) {
        json jobs = json::array();
        for (const v1::JobStatus& j : c.store.views.list_jobs(50)) jobs.push_back(job_json(j));
        send_json(r, {{"jobs", jobs}});
    });
    server.Get(R"(/api/jobs/([A-Za-z0-9_-]+))",
               [&c](const httplib::Request& q, httplib::Response& r) {
                   const std::string id = q.matches[1];
                   const auto st = c.store.views.job_status(id, true);
                   if (!st) {
                       r.status = 404;
                       return send_json(r, {{"error", "no job " + id}});
                   }
                   std::map<int, json> frames;
                   for (const v1::FrameStatus& f : st->frames())
                       frames[f.frame()] = {{"frame", f.frame()},   {"written", f.written()},
                                            {"output", f.output()}, {"tiles", json::array()},
                                            {"width", 0},           {"height", 0}};
                   for (const StoreViews::TileState& t : c.store.views.job_tiles(id)) {
                       json& f = frames[t.frame];
                       if (f.is_null()) continue;
                       // The same tile split into sample ranges shows as one tile: the least
                       // finished.
                       f["tiles"].push_back({{"x0", t.task.x0},
                                             {"y0", t.task.y0},
                                             {"x1", t.task.x1},
                                             {"y1", t.task.y1},
                                             {"state", tile_state_label(t.state)},
                                             {"worker", t.worker_id}});
                       f["width"] = std::max(f["width"].get<int>(), t.task.x1);
                       f["height"] = std::max(f["height"].get<int>(), t.task.y1);
                   }
                   json list = json::array();
                   for (auto& [n, f] : frames) list.push_back(f);
                   json notes = json::array();
                   for (const std::string& n : st->notes()) notes.push_back(n);
                   send_json(r, {{"job", job_json(*st)}, {"frames", list}, {"notes", notes}});
               });
    server.Get("/api/workers", [&c](const httplib::Request&, httplib::Response& r) {
        const double now = unix_now();
        json list = json::array();
        for (const StoreViews::WorkerInfo& w : c.store.views.workers()) {
            const char* state = c.worker_state(w, now);
            list.push_back({{"id", w.id},
                            {"name", w.name},
                            {"cores", w.cores},
                            {"version", w.version},
                            {"state", state},
                            {"job", w.job_id},
                            {"frame", w.frame},
                            {"task", w.task_id},
                            {"tasks_done", w.tasks_done},
                            {"failures", w.failures},
                            {"seen_seconds_ago", now - w.last_seen}});
        }
        send_json(r, {{"workers", list}});
    });
    // The parts of a written frame (names), for the page's layer picker.
    server.Get(R"(/api/frames/([A-Za-z0-9_-]+)/(-?[0-9]+))", [&c](const httplib::Request& q,
                                                                  httplib::Response& r) {
        std::string why;
        const std::string file = frame_file(c, q.matches[1], std::stoi(q.matches[2]), &why);
        if (file.empty()) {
            r.status = 404;
            return send_json(r, {{"error", why}});
        }
        json parts = json::array();
        try {
            const ExrFile exr(file); // headers only
            for (int i = 0; i < exr.parts(); ++i) parts.push_back(exr.header(i).name);
        } catch (const std::exception& e) {
            r.status = 500;
            return send_json(r, {{"error", e.what()}});
        }
        send_json(r, {{"parts", parts}});
    });
    // PNG preview of one part of a written frame, made once and kept under DIR/previews.
    server.Get(R"(/api/preview/([A-Za-z0-9_-]+)/(-?[0-9]+)\.png)", [&c](const httplib::Request& q,
                                                                        httplib::Response& r) {
        const std::string job = q.matches[1];
        const int frame = std::stoi(q.matches[2]);
        const std::string part = q.has_param("part") ? q.get_param_value("part") : "rgba";
        if (!safe_component(part)) {
            r.status = 400;
            return send_json(r, {{"error", "bad part name"}});
        }
        std::string why;
        const std::string file = frame_file(c, job, frame, &why);
        if (file.empty()) {
            r.status = 404;
            return send_json(r, {{"error", why}});
        }
        const fs::path png =
            fs::path(c.data_dir) / "previews" / job / (std::to_string(frame) + "." + part + ".png");
        try {
            if (!fs::exists(png)) {
                fs::create_directories(png.parent_path());
                bool found = false;
                const ExrFile exr(file); // the one part's pixels, not the frame's
                if (const int index = exr.find(part); index >= 0) {
                    const ExrPartData p = exr.read(index);
                    const int R = channel_ending(p.image, 'R'), G = channel_ending(p.image, 'G'),
                              B = channel_ending(p.image, 'B');
                    // A single-channel part (an AOV) shows as grey.
                    const int first = R >= 0 ? R : 0;
                    write_png_preview(png.string(), p.image, first, G >= 0 ? G : first,
                                      B >= 0 ? B : first);
                    found = true;
                }
                if (!found) {
                    r.status = 404;
                    return send_json(r, {{"error", "no part " + part}});
                }
            }
            std::ifstream in(png, std::ios::binary);
            std::ostringstream bytes;
            bytes << in.rdbuf();
            r.set_header("Cache-Control", "max-age=3600");
            r.set_content(bytes.str(), "image/png");
        } catch (const std::exception& e) {
            r.status = 500;
            send_json(r, {{"error", e.what()}});
        }
    });
}

} // namespace umbra::coord
