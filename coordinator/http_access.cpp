#include "coordinator/http_access.h"

#include <httplib.h>
#include <mutex>
#include <random>
#include <set>

#include "coordinator/http_context.h"
#include "proto/wire/security.h"

namespace umbra::coord {
namespace {

constexpr const char* kCookie = "umbra_session";

const char* kLoginPage = R"(<!doctype html>
<html><head><meta charset="utf-8"><title>Umbra — sign in</title>
<style>body{font:15px system-ui,sans-serif;background:#111;color:#ddd;display:flex;
justify-content:center;margin-top:15vh}form{background:#1c1c1c;padding:24px 28px;border-radius:8px}
input{font:inherit;padding:6px;width:22em;margin:8px 0}button{font:inherit;padding:6px 14px}
.err{color:#f77}</style></head>
<body><form method="post" action="/login"><h2>Umbra coordinator</h2>
<p>This dashboard shows the farm's jobs and frames: sign in with the client token.</p>
<label>Token<br><input id="token" name="token" type="password" autofocus></label><br>
MESSAGE<button id="signin" type="submit">Sign in</button></form></body></html>
)";

std::string random_session() {
    std::random_device rd;
    std::string s;
    static const char* hex = "0123456789abcdef";
    for (int i = 0; i < 32; ++i) s += hex[rd() & 15];
    return s;
}

std::string login_page(const std::string& message) {
    std::string page = kLoginPage;
    page.replace(page.find("MESSAGE"), 7,
                 message.empty() ? "" : "<p class=\"err\">" + message + "</p>");
    return page;
}

struct Sessions {
    std::mutex mu;
    std::set<std::string> ids;
};

std::string cookie_value(const httplib::Request& q, const std::string& name) {
    const std::string cookies = q.get_header_value("Cookie");
    for (size_t at = 0; at < cookies.size();) {
        size_t end = cookies.find(';', at);
        if (end == std::string::npos) end = cookies.size();
        std::string part = cookies.substr(at, end - at);
        while (!part.empty() && part.front() == ' ') part.erase(0, 1);
        if (part.rfind(name + "=", 0) == 0) return part.substr(name.size() + 1);
        at = end + 1;
    }
    return "";
}

} // namespace

void add_http_access(httplib::Server& server, HttpContext& c, bool secure_cookies) {
    if (!c.needs_token) return;
    const std::string token = c.client_token;
    auto sessions = std::make_shared<Sessions>();
    auto authorized = [token, sessions](const httplib::Request& q) {
        if (token.empty()) return true; // --insecure: the operator chose an open port
        const std::string auth = q.get_header_value("Authorization");
        if (auth.rfind("Bearer ", 0) == 0 && wire::same_secret(token, auth.substr(7))) return true;
        const std::string sid = cookie_value(q, kCookie);
        std::lock_guard<std::mutex> l(sessions->mu);
        return !sid.empty() && sessions->ids.count(sid) > 0;
    };
    const bool metrics_open = c.metrics_open;
    server.set_pre_routing_handler(
        [authorized, metrics_open](const httplib::Request& q, httplib::Response& r) {
            if (q.path == "/healthz" || q.path == "/login" ||
                (metrics_open && q.path == "/metrics") || authorized(q))
                return httplib::Server::HandlerResponse::Unhandled;
            if (q.path == "/" && q.method == "GET") {
                r.status = 303;
                r.set_header("Location", "/login");
            } else {
                r.status = 401;
                r.set_header("WWW-Authenticate", "Bearer realm=\"umbra\"");
                r.set_content("this coordinator's HTTP port needs the client token: send "
                              "\"Authorization: Bearer TOKEN\" or sign in at /login\n",
                              "text/plain");
            }
            return httplib::Server::HandlerResponse::Handled;
        });
    server.Get("/login", [](const httplib::Request&, httplib::Response& r) {
        r.set_content(login_page(""), "text/html; charset=utf-8");
    });
    server.Post("/login", [token, sessions, secure_cookies, &c](const httplib::Request& q,
                                                                httplib::Response& r) {
        if (token.empty() || !q.has_param("token") ||
            !wire::same_secret(token, q.get_param_value("token"))) {
            c.counters.auth_refused++;
            r.status = 401;
            r.set_content(login_page("That is not this coordinator's client token."),
                          "text/html; charset=utf-8");
            return;
        }
        const std::string sid = random_session();
        {
            std::lock_guard<std::mutex> l(sessions->mu);
            if (sessions->ids.size() > 10000) sessions->ids.clear(); // bounded; sign in again
            sessions->ids.insert(sid);
        }
        r.status = 303;
        r.set_header("Location", "/");
        r.set_header("Set-Cookie", std::string(kCookie) + "=" + sid +
                                       "; Path=/; HttpOnly; SameSite=Strict" +
                                       (secure_cookies ? "; Secure" : ""));
    });
    server.Post("/logout", [sessions](const httplib::Request& q, httplib::Response& r) {
        const std::string sid = cookie_value(q, kCookie);
        {
            std::lock_guard<std::mutex> l(sessions->mu);
            sessions->ids.erase(sid);
        }
        r.status = 303;
        r.set_header("Location", "/login");
        r.set_header("Set-Cookie", std::string(kCookie) + "=; Path=/; Max-Age=0");
    });
}

} // namespace umbra::coord
