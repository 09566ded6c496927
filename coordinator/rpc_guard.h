#pragma once
// Every RPC handler's way in: the caller's role is authorized first (a call without the right
// token or certificate gets UNAUTHENTICATED and changes nothing), and an exception on the way
// (the store's disk full, a bug) becomes an INTERNAL status instead of taking the process down.
#include <cstdio>
#include <grpcpp/grpcpp.h>

#include "coordinator/coordinator.h"
#include "core/util/bounded_text.h"
#include "core/util/log.h"
#include "proto/wire/security.h"

namespace umbra::coord {

template <class Body>
grpc::Status guarded(Coordinator& c, const grpc::ServerContext* ctx, wire::Role role,
                     const char* rpc, Body&& body) {
    if (grpc::Status s = wire::authorize(*ctx, c.security(), role); !s.ok()) {
        c.counters.auth_refused++;
        return s;
    }
    try {
        return body();
    } catch (const std::exception& e) {
        log_warning(strprintf("%s failed: %s", rpc, e.what()));
        return grpc::Status(grpc::StatusCode::INTERNAL,
                            bound_text(std::string(rpc) + ": " + e.what()));
    }
}

} // namespace umbra::coord
