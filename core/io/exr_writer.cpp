#include "core/io/exr_writer.h"

#include <openexr.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdarg>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <stdexcept>
#include <tuple>
#include <unistd.h>

namespace umbra {
namespace fs = std::filesystem;

namespace {

// The file the library writes through: every write is checked (a full disk throws while
// writing, not in a destructor), and the first error is kept for the message.
struct CheckedFile {
    std::string path;
    int fd = -1;
    std::string error;
};

int64_t write_at(exr_const_context_t ctxt, void* user, const void* buffer, uint64_t size,
                 uint64_t offset, exr_stream_error_func_ptr_t error_cb) {
    CheckedFile& f = *static_cast<CheckedFile*>(user);
    const char* p = static_cast<const char*>(buffer);
    uint64_t done = 0;
    while (done < size) {
        const ssize_t w = ::pwrite(f.fd, p + done, size_t(size - done), off_t(offset + done));
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            if (f.error.empty()) f.error = std::string("cannot write: ") + std::strerror(errno);
            error_cb(ctxt, EXR_ERR_WRITE_IO, "%s", f.error.c_str());
            return -1;
        }
        done += uint64_t(w);
    }
    return int64_t(size);
}

thread_local std::string g_last_error;

void keep_error(exr_const_context_t, exr_result_t code, const char* msg) {
    g_last_error = msg ? msg : exr_get_default_error_message(code);
}

// Bytes of one chunk as written, for chunks that are all one value.
struct ConstantChunk {
    int channels, rows;
    uint32_t bits;
    bool operator<(const ConstantChunk& o) const {
        return std::tie(channels, rows, bits) < std::tie(o.channels, o.rows, o.bits);
    }
};

// The encoder's last stage: writes the chunk and, when asked (encoding_user_data), keeps a
// copy of its bytes.
exr_result_t write_and_keep(exr_encode_pipeline_t* enc) {
    // A chunk that did not shrink is stored raw: readers take a chunk as big as its pixels for
    // uncompressed. OpenEXR 3.1.5's ZIP encoder keeps a zlib stream exactly that big as it is,
    // which readers then misread (found by a test of random pixels), so such a chunk is
    // written from the packed pixels here.
    const void* bytes = enc->compressed_buffer;
    uint64_t size = enc->compressed_bytes;
    if (size >= enc->packed_bytes) bytes = enc->packed_buffer, size = enc->packed_bytes;
    const exr_result_t rv = exr_write_scanline_chunk(
        const_cast<exr_context_t>(enc->context), enc->part_index, enc->chunk.start_y, bytes, size);
    if (rv == EXR_ERR_SUCCESS && enc->encoding_user_data) {
        auto* keep = static_cast<std::vector<uint8_t>*>(enc->encoding_user_data);
        const auto* b = static_cast<const uint8_t*>(bytes);
        keep->assign(b, b + size);
    }
    return rv;
}

class Writer {
public:
    Writer(exr_context_t ctx, int width) : ctx_(ctx), width_(width) {}

    void part(int index, const ExrPartSource& src, int height) {
        int32_t lines = 1;
        check(exr_get_scanlines_per_chunk(ctx_, index, &lines), "chunk size");
        const int nc = int(src.channels.size());
        std::vector<float> buf(size_t(width_) * size_t(lines) * size_t(nc));
        exr_encode_pipeline_t enc = {};
        bool started = false;
        try {
            for (int y = 0; y < height; y += lines) {
                const int y1 = std::min(height, y + lines);
                const std::optional<float> constant = src.fill(y, y1, buf.data());
                std::vector<uint8_t>* keep = nullptr;
                if (constant) {
                    uint32_t bits;
                    std::memcpy(&bits, &*constant, sizeof bits);
                    std::vector<uint8_t>& bytes = constants_[{nc, y1 - y, bits}];
                    if (!bytes.empty()) {
                        check(exr_write_scanline_chunk(ctx_, index, y, bytes.data(), bytes.size()),
                              src.name);
                        ++stats_.chunks_copied;
                        continue;
                    }
                    std::fill(buf.begin(), buf.begin() + size_t(width_) * (y1 - y) * nc, *constant);
                    keep = &bytes;
                }
                exr_chunk_info_t chunk;
                check(exr_write_scanline_chunk_info(ctx_, index, y, &chunk), src.name);
                if (!started) {
                    check(exr_encoding_initialize(ctx_, index, &chunk, &enc), src.name);
                    started = true;
                    bind(enc, src, buf.data());
                    check(exr_encoding_choose_default_routines(ctx_, index, &enc), src.name);
                    enc.write_fn = &write_and_keep;
                } else {
                    check(exr_encoding_update(ctx_, index, &chunk, &enc), src.name);
                    bind(enc, src, buf.data());
                }
                enc.encoding_user_data = keep;
                check(exr_encoding_run(ctx_, index, &enc), src.name);
                ++stats_.chunks_encoded;
            }
        } catch (...) {
            if (started) exr_encoding_destroy(ctx_, &enc);
            throw;
        }
        if (started) exr_encoding_destroy(ctx_, &enc);
    }

    const ExrWriteStats& stats() const { return stats_; }

private:
    void bind(exr_encode_pipeline_t& enc, const ExrPartSource& src, const float* buf) const {
        const int nc = int(src.channels.size());
        for (int c = 0; c < enc.channel_count; ++c) {
            exr_coding_channel_info_t& ch = enc.channels[c];
            int k = 0;
            while (k < nc && src.channels[size_t(k)] != ch.channel_name) ++k;
            if (k == nc) throw std::runtime_error("part '" + src.name + "': unknown channel");
            ch.encode_from_ptr = reinterpret_cast<const uint8_t*>(buf + k);
            ch.user_pixel_stride = int32_t(sizeof(float)) * nc;
            ch.user_line_stride = int32_t(sizeof(float)) * nc * width_;
            ch.user_bytes_per_element = sizeof(float);
            ch.user_data_type = EXR_PIXEL_FLOAT;
        }
    }
    static void check(exr_result_t rv, const std::string& what) {
        if (rv == EXR_ERR_SUCCESS) return;
        std::string msg = g_last_error.empty() ? exr_get_default_error_message(rv) : g_last_error;
        throw std::runtime_error(what + ": " + msg);
    }

    exr_context_t ctx_;
    int width_;
    std::map<ConstantChunk, std::vector<uint8_t>> constants_;
    ExrWriteStats stats_;
};

void fsync_folder(const std::string& dir) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    ::fsync(fd);
    ::close(fd);
}

} // namespace

ExrWriteStats write_exr_parts(const std::string& path, int width, int height,
                              const std::vector<ExrPartSource>& parts, ExrCompression compression) {
    if (parts.empty()) throw std::runtime_error(path + ": no image parts to write");
    if (width <= 0 || height <= 0) throw std::runtime_error(path + ": empty image");
    const fs::path dest(path);
    const fs::path dir = dest.has_parent_path() ? dest.parent_path() : fs::path(".");
    // A hidden name in the same folder, so the final rename stays on one filesystem; unique per
    // call, so two threads writing the same frame never share it.
    static std::atomic<unsigned> serial{0};
    std::string tmp_name = ".";
    tmp_name += dest.filename().string();
    tmp_name += ".tmp-";
    tmp_name += std::to_string(::getpid());
    tmp_name += '-';
    tmp_name += std::to_string(serial++);
    CheckedFile file;
    file.path = (dir / tmp_name).string();
    const exr_compression_t comp = compression == ExrCompression::Zip   ? EXR_COMPRESSION_ZIP
                                   : compression == ExrCompression::Piz ? EXR_COMPRESSION_PIZ
                                                                        : EXR_COMPRESSION_NONE;
    exr_context_t ctx = nullptr;
    ExrWriteStats stats;
    try {
        file.fd = ::open(file.path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (file.fd < 0)
            throw std::runtime_error(std::string("cannot create: ") + std::strerror(errno));
        g_last_error.clear();
        exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
        init.user_data = &file;
        init.write_fn = &write_at;
        init.error_handler_fn = &keep_error;
        auto check = [&](exr_result_t rv, const std::string& what) {
            if (rv == EXR_ERR_SUCCESS) return;
            throw std::runtime_error(
                what + ": " +
                (file.error.empty()
                     ? (g_last_error.empty() ? exr_get_default_error_message(rv) : g_last_error)
                     : file.error));
        };
        check(exr_start_write(&ctx, file.path.c_str(), EXR_WRITE_FILE_DIRECTLY, &init), "start");
        // Attribute and channel names longer than 31 bytes ("umbra/zero_radiance_paths_percent",
        // layer channels of many casters), as the C++ library allows.
        check(exr_set_longname_support(ctx, 1), "long names");
        for (const ExrPartSource& part : parts) {
            int index = 0;
            check(exr_add_part(ctx, part.name.c_str(), EXR_STORAGE_SCANLINE, &index),
                  "part '" + part.name + "'");
            check(exr_initialize_required_attr_simple(ctx, index, width, height, comp),
                  "part '" + part.name + "'");
            for (const std::string& c : part.channels)
                check(exr_add_channel(ctx, index, c.c_str(), EXR_PIXEL_FLOAT,
                                      EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1),
                      "part '" + part.name + "', channel '" + c + "'");
            for (const auto& [k, v] : part.attributes)
                check(exr_attr_set_string(ctx, index, k.c_str(), v.c_str()),
                      "part '" + part.name + "', attribute '" + k + "'");
        }
        check(exr_write_header(ctx), "header");
        Writer writer(ctx, width);
        for (size_t i = 0; i < parts.size(); ++i) writer.part(int(i), parts[i], height);
        stats = writer.stats();
        // Writes the chunk offset tables.
        check(exr_finish(&ctx), "finish");
        ctx = nullptr;
        if (!file.error.empty()) throw std::runtime_error(file.error);
        if (::fsync(file.fd) != 0)
            throw std::runtime_error(std::string("cannot sync: ") + std::strerror(errno));
        const int fd = file.fd;
        file.fd = -1;
        if (::close(fd) != 0)
            throw std::runtime_error(std::string("cannot close: ") + std::strerror(errno));
        fs::rename(file.path, dest);
        fsync_folder(dir.string());
    } catch (const std::exception& e) {
        if (ctx) exr_finish(&ctx);
        if (file.fd >= 0) ::close(file.fd);
        std::error_code ec;
        fs::remove(file.path, ec);
        throw std::runtime_error(path + ": cannot write EXR: " + e.what());
    }
    return stats;
}

} // namespace umbra
