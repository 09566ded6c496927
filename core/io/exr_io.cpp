#include "core/io/exr_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputPart.h>
#include <ImfMultiPartInputFile.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <ImfStringAttribute.h>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <stdexcept>
#include <unistd.h>

namespace umbra {
namespace fs = std::filesystem;

namespace {

// The EXR's bytes go through a file descriptor whose every write is checked, then fsynced:
// a full disk or an I/O error throws while writing, so a truncated temporary file is never
// renamed into place (a buffered stream can lose such errors in its destructor).
class CheckedFileStream final : public Imf::OStream {
public:
    explicit CheckedFileStream(const std::string& path) : Imf::OStream(path.c_str()), path_(path) {
        fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (fd_ < 0) fail("cannot create");
    }
    ~CheckedFileStream() override {
        if (fd_ >= 0) ::close(fd_);
    }
    void write(const char c[], int n) override {
        buffer_.insert(buffer_.end(), c, c + n);
        if (buffer_.size() >= (1u << 20)) flush();
    }
    uint64_t tellp() override { return pos_ + buffer_.size(); }
    void seekp(uint64_t pos) override {
        flush();
        if (::lseek(fd_, off_t(pos), SEEK_SET) < 0) fail("cannot seek");
        pos_ = pos;
    }
    // Everything on disk; throws on any error.
    void finish() {
        // An error inside OpenEXR's destructor (it writes the offset tables) is swallowed there;
        // it is remembered here.
        if (!error_.empty()) throw std::runtime_error(error_);
        flush();
        if (::fsync(fd_) != 0) fail("cannot sync");
        const int fd = fd_;
        fd_ = -1;
        if (::close(fd) != 0) fail("cannot close");
    }

private:
    void flush() {
        size_t done = 0;
        while (done < buffer_.size()) {
            const ssize_t w = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
            if (w < 0 && errno == EINTR) continue;
            if (w <= 0) fail("cannot write");
            done += size_t(w);
        }
        pos_ += buffer_.size();
        buffer_.clear();
    }
    [[noreturn]] void fail(const char* what) {
        error_ = path_ + ": " + what + ": " + std::strerror(errno);
        throw std::runtime_error(error_);
    }

    std::string path_, error_;
    int fd_ = -1;
    uint64_t pos_ = 0;
    std::vector<char> buffer_;
};

} // namespace

static void fsync_path(const std::string& p, bool directory) {
    const int fd = ::open(p.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
    if (fd < 0) return;
    const int rc = ::fsync(fd);
    ::close(fd);
    if (rc != 0 && !directory) throw std::runtime_error(p + ": fsync failed");
}

void write_exr(const std::string& path, const std::vector<ExrPart>& parts,
               ExrCompression compression) {
    if (parts.empty()) throw std::runtime_error(path + ": no image parts to write");
    const int w = parts[0].image->width, h = parts[0].image->height;
    std::vector<Imf::Header> headers;
    for (const ExrPart& part : parts) {
        if (part.image->width != w || part.image->height != h)
            throw std::runtime_error(path + ": part '" + part.name + "' has a different size");
        Imf::Header hd(w, h);
        hd.setName(part.name);
        hd.setType(Imf::SCANLINEIMAGE);
        hd.compression() = compression == ExrCompression::Zip   ? Imf::ZIP_COMPRESSION
                           : compression == ExrCompression::Piz ? Imf::PIZ_COMPRESSION
                                                                : Imf::NO_COMPRESSION;
        for (const ExrChannel& c : part.channels)
            hd.channels().insert(c.name, Imf::Channel(Imf::FLOAT));
        for (const auto& [k, v] : part.attributes) hd.insert(k, Imf::StringAttribute(v));
        headers.push_back(hd);
    }
    const fs::path dest(path);
    const fs::path dir = dest.has_parent_path() ? dest.parent_path() : fs::path(".");
    // A hidden name in the same folder, so the final rename stays on one filesystem. (Built by
    // append: GCC 12 warns, falsely, on "." + string under -Wrestrict.)
    std::string tmp_name = ".";
    tmp_name += dest.filename().string();
    tmp_name += ".tmp-";
    tmp_name += std::to_string(::getpid());
    // Unique per call too: two threads writing the same frame must not share a temp file.
    static std::atomic<unsigned> serial{0};
    tmp_name += '-';
    tmp_name += std::to_string(serial++);
    const std::string tmp = (dir / tmp_name).string();
    try {
        CheckedFileStream stream(tmp);
        {
            Imf::MultiPartOutputFile file(stream, headers.data(), int(headers.size()));
            for (size_t i = 0; i < parts.size(); ++i) {
                const Image& img = *parts[i].image;
                const size_t xs = sizeof(float) * img.channels(), ys = xs * img.width;
                Imf::FrameBuffer fb;
                for (const ExrChannel& c : parts[i].channels)
                    fb.insert(c.name,
                              Imf::Slice(Imf::FLOAT, (char*)(img.data.data() + c.source), xs, ys));
                Imf::OutputPart out(file, int(i));
                out.setFrameBuffer(fb);
                out.writePixels(h);
            }
        }
        stream.finish();
        fs::rename(tmp, dest);
        fsync_path(dir.string(), true);
    } catch (const std::exception& e) {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw std::runtime_error(path + ": cannot write EXR: " + e.what());
    }
}

std::vector<ExrPartData> read_exr(const std::string& path) {
    std::vector<ExrPartData> out;
    try {
        Imf::MultiPartInputFile file(path.c_str());
        for (int i = 0; i < file.parts(); ++i) {
            const Imf::Header& hd = file.header(i);
            ExrPartData pd;
            pd.name = hd.hasName() ? hd.name() : "part" + std::to_string(i);
            for (auto it = hd.begin(); it != hd.end(); ++it)
                if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
                    pd.attributes[it.name()] = s->value();
            const Imath::Box2i dw = hd.dataWindow();
            const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
            pd.image.width = w, pd.image.height = h;
            for (auto c = hd.channels().begin(); c != hd.channels().end(); ++c)
                pd.image.channel_names.push_back(c.name());
            const int nc = pd.image.channels();
            pd.image.data.assign(size_t(w) * h * nc, 0.0f);
            Imf::FrameBuffer fb;
            const size_t xs = sizeof(float) * nc, ys = xs * w;
            for (int c = 0; c < nc; ++c) {
                char* base = (char*)(pd.image.data.data() + c) - dw.min.x * xs - dw.min.y * ys;
                fb.insert(pd.image.channel_names[c], Imf::Slice(Imf::FLOAT, base, xs, ys));
            }
            Imf::InputPart in(file, i);
            in.setFrameBuffer(fb);
            in.readPixels(dw.min.y, dw.max.y);
            out.push_back(std::move(pd));
        }
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": cannot read EXR: " + e.what());
    }
    return out;
}

} // namespace umbra
