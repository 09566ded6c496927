#pragma once
// The receiving half of a chunked upload (UploadBlob, CompleteTask): after the header, data
// chunks go straight into a VerifiedFileWriter, never all in memory, and never more bytes than
// the header announced.
#include <grpcpp/grpcpp.h>

#include "proto/wire/verified_file.h"

namespace umbra::wire {

// `Chunk` is a message with a `header` / `data` oneof; `reader` has already yielded the header.
template <class Reader, class Chunk>
grpc::Status receive_chunks(Reader& reader, Chunk& msg, VerifiedFileWriter& out,
                            uint64_t announced_bytes) {
    while (reader.Read(&msg)) {
        if (msg.has_header())
            return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                "a second header in the middle of the stream");
        if (out.size() + msg.data().size() > announced_bytes)
            return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                "more bytes than the header announced (" +
                                    std::to_string(announced_bytes) + ")");
        if (!out.write(msg.data().data(), msg.data().size()))
            return grpc::Status(grpc::StatusCode::INTERNAL, out.error());
    }
    return grpc::Status::OK;
}

} // namespace umbra::wire
