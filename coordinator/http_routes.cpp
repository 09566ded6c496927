#include "coordinator/http_routes.h"

#include <httplib.h>

#include "coordinator/http_context.h"

namespace umbra::coord {

void add_http_routes(httplib::Server& server, HttpContext& c) {
    server.Get("/healthz", [&c](const httplib::Request&, httplib::Response& r) {
        if (c.stopping()) {
            r.status = 503;
            r.set_content("stopping\n", "text/plain");
            return;
        }
        c.store.changes(); // the store answers
        r.set_content("ok\n", "text/plain");
    });
    server.Get("/metrics", [&c](const httplib::Request&, httplib::Response& r) {
        r.set_content(metrics_text(c), "text/plain; version=0.0.4");
    });
    add_dashboard_routes(server, c);
}

} // namespace umbra::coord
