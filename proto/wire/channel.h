#pragma once
// What every farm program agrees on about the wire: chunk size, message limits, channels.
#include <cstddef>
#include <functional>
#include <memory>
#include <string>

#include "proto/wire/security.h"

namespace grpc {
class Channel;
class ServerBuilder;
class ClientContext;
} // namespace grpc

namespace umbra::wire {

// Streamed payloads (tile results, blobs, EXRs) travel in chunks of this size, well under
// gRPC's 4 MB default, so no side needs a raised limit for bulk data.
constexpr size_t kChunkBytes = 1 << 20;
// Largest single message accepted: a chunk plus its envelope, or a job with many assets.
constexpr int kMaxMessageBytes = 16 << 20;

// A channel to HOST:PORT with Umbra's message limits, and `security` (token, TLS) applied to
// every call made on it.
std::shared_ptr<grpc::Channel> make_channel(const std::string& target,
                                            const ClientSecurity& security = {});
void configure_server(grpc::ServerBuilder& builder);
// Streams a file in kChunkBytes pieces through `write(data, size)`; false if the file cannot be
// read or `write` refuses (the peer went away).
bool stream_file(const std::string& path, const std::function<bool(const char*, size_t)>& write);
// Sets a deadline `seconds` from now on `ctx`.
void set_deadline(grpc::ClientContext& ctx, double seconds);

} // namespace umbra::wire
