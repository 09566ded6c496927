#include "proto/wire/channel.h"

#include <chrono>
#include <fstream>
#include <grpcpp/grpcpp.h>
#include <vector>

namespace umbra::wire {

std::shared_ptr<grpc::Channel> make_channel(const std::string& target) {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(kMaxMessageBytes);
    args.SetMaxSendMessageSize(kMaxMessageBytes);
    // Reconnect quickly after a coordinator restart instead of gRPC's backoff of up to 2 min.
    args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 2000);
    return grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args);
}

void configure_server(grpc::ServerBuilder& builder) {
    builder.SetMaxReceiveMessageSize(kMaxMessageBytes);
    builder.SetMaxSendMessageSize(kMaxMessageBytes);
}

bool stream_file(const std::string& path, const std::function<bool(const char*, size_t)>& write) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::vector<char> buf(kChunkBytes);
    while (in) {
        in.read(buf.data(), std::streamsize(buf.size()));
        if (in.gcount() <= 0) break;
        if (!write(buf.data(), size_t(in.gcount()))) return false;
    }
    return !in.bad();
}

void set_deadline(grpc::ClientContext& ctx, double seconds) {
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::milliseconds(int64_t(seconds * 1000)));
}

} // namespace umbra::wire
