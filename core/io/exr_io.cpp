#include "core/io/exr_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputPart.h>
#include <ImfMultiPartInputFile.h>
#include <ImfStringAttribute.h>
#include <filesystem>
#include <stdexcept>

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
