#include "core/io/exr_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputPart.h>
#include <ImfMultiPartInputFile.h>
#include <ImfStringAttribute.h>
#include <filesystem>
#include <stdexcept>

#include "core/io/image_length_check.h"

namespace umbra {

void write_exr(const std::string& path, const std::vector<ExrPart>& parts,
               ExrCompression compression) {
    if (parts.empty()) throw std::runtime_error(path + ": no image parts to write");
    const int w = parts[0].image->width, h = parts[0].image->height;
    std::vector<ExrPartSource> sources;
    for (const ExrPart& part : parts) {
        if (part.image->width != w || part.image->height != h)
            throw std::runtime_error(path + ": part '" + part.name + "' has a different size");
        ExrPartSource src;
        src.name = part.name;
        src.attributes = part.attributes;
        for (const ExrChannel& c : part.channels) src.channels.push_back(c.name);
        const Image* img = part.image;
        const std::vector<ExrChannel>* channels = &part.channels;
        src.fill = [img, channels, w](int y0, int y1, float* out) -> std::optional<float> {
            const int nc = int(channels->size()), ic = img->channels();
            for (size_t p = size_t(y0) * w; p < size_t(y1) * w; ++p)
                for (int c = 0; c < nc; ++c)
                    *out++ = img->data[p * ic + size_t((*channels)[size_t(c)].source)];
            return std::nullopt;
        };
        sources.push_back(std::move(src));
    }
    write_exr_parts(path, w, h, sources, compression);
}

struct ExrFile::Impl {
    Imf::MultiPartInputFile file;
    explicit Impl(const std::string& path) : file(path.c_str()) {}
};

ExrFile::ExrFile(const std::string& path) : path_(path) {
    check_image_lengths(path);
    try {
        impl_ = std::make_unique<Impl>(path);
        for (int i = 0; i < impl_->file.parts(); ++i) {
            const Imf::Header& hd = impl_->file.header(i);
            ExrPartHeader h;
            h.name = hd.hasName() ? hd.name() : "part" + std::to_string(i);
            for (auto it = hd.begin(); it != hd.end(); ++it)
                if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
                    h.attributes[it.name()] = s->value();
            const Imath::Box2i dw = hd.dataWindow();
            h.width = dw.max.x - dw.min.x + 1, h.height = dw.max.y - dw.min.y + 1;
            for (auto c = hd.channels().begin(); c != hd.channels().end(); ++c)
                h.channel_names.push_back(c.name());
            headers_.push_back(std::move(h));
        }
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": cannot read EXR: " + e.what());
    }
}

ExrFile::~ExrFile() = default;

int ExrFile::find(const std::string& name) const {
    for (size_t i = 0; i < headers_.size(); ++i)
        if (headers_[i].name == name) return int(i);
    return -1;
}

ExrPartData ExrFile::read(int i) const {
    ExrPartData pd;
    try {
        const ExrPartHeader& h = headers_.at(size_t(i));
        pd.name = h.name;
        pd.attributes = h.attributes;
        const Imath::Box2i dw = impl_->file.header(i).dataWindow();
        const int w = h.width, ht = h.height;
        pd.image.width = w, pd.image.height = ht;
        pd.image.channel_names = h.channel_names;
        const int nc = pd.image.channels();
        pd.image.data.assign(size_t(w) * ht * nc, 0.0f);
        Imf::FrameBuffer fb;
        const size_t xs = sizeof(float) * nc, ys = xs * w;
        for (int c = 0; c < nc; ++c) {
            char* base = (char*)(pd.image.data.data() + c) - dw.min.x * xs - dw.min.y * ys;
            fb.insert(pd.image.channel_names[c], Imf::Slice(Imf::FLOAT, base, xs, ys));
        }
        Imf::InputPart in(impl_->file, i);
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
    } catch (const std::exception& e) {
        throw std::runtime_error(path_ + ": cannot read EXR: " + e.what());
    }
    return pd;
}

std::vector<ExrPartData> read_exr(const std::string& path) {
    const ExrFile file(path);
    std::vector<ExrPartData> out;
    for (int i = 0; i < file.parts(); ++i) out.push_back(file.read(i));
    return out;
}
} // namespace umbra
