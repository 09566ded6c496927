#include "proto/wire/channel.h"

#include <chrono>
#include <fstream>
#include <grpcpp/grpcpp.h>
#include <grpcpp/support/client_interceptor.h>
#include <stdexcept>
#include <vector>

namespace umbra::wire {

namespace {

// Adds the bearer token to every call's metadata. An interceptor rather than call credentials:
// gRPC refuses call credentials on a channel without TLS, and a token over loopback or a
// private network is a supported setup.
class TokenInterceptor final : public grpc::experimental::Interceptor {
public:
    explicit TokenInterceptor(const std::string& header) : header_(header) {}
    void Intercept(grpc::experimental::InterceptorBatchMethods* m) override {
        if (m->QueryInterceptionHookPoint(
                grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA))
            m->GetSendInitialMetadata()->insert({"authorization", header_});
        m->Proceed();
    }

private:
    const std::string& header_;
};

class TokenInterceptorFactory final : public grpc::experimental::ClientInterceptorFactoryInterface {
public:
    explicit TokenInterceptorFactory(std::string token) : header_("Bearer " + std::move(token)) {}
    grpc::experimental::Interceptor*
    CreateClientInterceptor(grpc::experimental::ClientRpcInfo*) override {
        return new TokenInterceptor(header_);
    }

private:
    std::string header_;
};

} // namespace

std::shared_ptr<grpc::Channel> make_channel(const std::string& target,
                                            const ClientSecurity& security) {
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(kMaxMessageBytes);
    args.SetMaxSendMessageSize(kMaxMessageBytes);
    // Reconnect quickly after a coordinator restart instead of gRPC's backoff of up to 2 min.
    args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 2000);
    std::shared_ptr<grpc::ChannelCredentials> creds = grpc::InsecureChannelCredentials();
    if (!security.tls_ca.empty()) {
        grpc::SslCredentialsOptions tls;
        tls.pem_root_certs = read_small_file(security.tls_ca, "--tls-ca");
        if (!security.tls_cert.empty() || !security.tls_key.empty()) {
            tls.pem_cert_chain = read_small_file(security.tls_cert, "--tls-cert");
            tls.pem_private_key = read_small_file(security.tls_key, "--tls-key");
        }
        creds = grpc::SslCredentials(tls);
        if (!security.tls_server_name.empty())
            args.SetSslTargetNameOverride(security.tls_server_name);
    } else if (!security.tls_cert.empty() || !security.tls_key.empty()) {
        throw std::runtime_error("--tls-cert/--tls-key need --tls-ca (the coordinator's CA)");
    }
    if (security.token.empty()) return grpc::CreateCustomChannel(target, creds, args);
    std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> icpt;
    icpt.push_back(std::make_unique<TokenInterceptorFactory>(security.token));
    return grpc::experimental::CreateCustomChannelWithInterceptors(target, creds, args,
                                                                   std::move(icpt));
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
