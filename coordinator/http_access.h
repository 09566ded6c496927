#pragma once
// Who may read the coordinator's HTTP port (docs/operations.md). The dashboard and the frame and
// layer previews show a studio's unreleased shots, so beyond loopback (or with --http-auth)
// every route but /healthz needs the client token: as "Authorization: Bearer TOKEN" (scripts,
// Prometheus) or through a small login page that sets a session cookie (browsers). /metrics can
// be opened on its own (--metrics-open).
namespace httplib {
class Server;
}

namespace umbra::coord {

struct HttpContext;

// Installs the check in front of every route, and /login, /logout. Does nothing when the port
// needs no token (loopback without --http-auth).
void add_http_access(httplib::Server& server, HttpContext& c, bool secure_cookies);

} // namespace umbra::coord
