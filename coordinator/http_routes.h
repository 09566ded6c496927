#pragma once
// The coordinator's --http port: /healthz, Prometheus /metrics, and the dashboard (/ and its
// JSON under /api/). Read-only and token-free, so bind it to a private address.
#include <string>

namespace httplib {
class Server;
}

namespace umbra::coord {

struct HttpContext;

void add_http_routes(httplib::Server& server, HttpContext& c);

// The parts of the page and its data (metrics_page.cpp, dashboard.cpp, dashboard_page.cpp).
std::string metrics_text(HttpContext& c);
const char* dashboard_html();
void add_dashboard_routes(httplib::Server& server, HttpContext& c);

} // namespace umbra::coord
