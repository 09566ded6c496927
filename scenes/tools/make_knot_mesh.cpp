// Writes a closed, watertight triangle mesh (OBJ) of a tube swept along a (p, q) torus knot: the
// stand-in for the paper's dragon, a closed shape with thin parts and self-occlusion that a
// homogeneous medium can fill. Usage: make_knot_mesh --out FILE.obj [--p 2] [--q 3]
// [--segments 240] [--sides 20] [--radius 0.12]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

struct V {
    double x, y, z;
};
V operator+(V a, V b) {
    return {a.x + b.x, a.y + b.y, a.z + b.z};
}
V operator-(V a, V b) {
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}
V operator*(V a, double s) {
    return {a.x * s, a.y * s, a.z * s};
}
V cross(V a, V b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double dot(V a, V b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
V normalize(V a) {
    return a * (1 / std::sqrt(dot(a, a)));
}

V knot(double t, int p, int q) {
    const double r = 0.55 + 0.25 * std::cos(q * t);
    return {r * std::cos(p * t), 0.25 * std::sin(q * t), r * std::sin(p * t)};
}

} // namespace

int main(int argc, char** argv) {
    std::string out;
    int p = 2, q = 3, segments = 240, sides = 20;
    double radius = 0.12;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (i + 1 >= argc) {
            std::fprintf(stderr, "make_knot_mesh: %s needs a value\n", a.c_str());
            return 2;
        }
        const char* v = argv[++i];
        if (a == "--out")
            out = v;
        else if (a == "--p")
            p = std::atoi(v);
        else if (a == "--q")
            q = std::atoi(v);
        else if (a == "--segments")
            segments = std::atoi(v);
        else if (a == "--sides")
            sides = std::atoi(v);
        else if (a == "--radius")
            radius = std::atof(v);
        else {
            std::fprintf(stderr, "make_knot_mesh: unknown argument %s\n", a.c_str());
            return 2;
        }
    }
    if (out.empty() || segments < 8 || sides < 3 || radius <= 0) {
        std::fprintf(stderr, "usage: make_knot_mesh --out FILE.obj [--p P] [--q Q] [--segments N] "
                             "[--sides N] [--radius R]\n");
        return 2;
    }
    // Parallel-transport frames along the closed curve; the twist left at the end is spread
    // evenly so that the last ring matches the first and the tube closes without a seam.
    std::vector<V> c(segments), tan(segments), nrm(segments);
    for (int i = 0; i < segments; ++i) c[i] = knot(2 * M_PI * i / segments, p, q);
    for (int i = 0; i < segments; ++i)
        tan[i] = normalize(c[(i + 1) % segments] - c[(i + segments - 1) % segments]);
    V n0 = normalize(cross(tan[0], {0, 1, 0.3}));
    nrm[0] = n0;
    for (int i = 1; i < segments; ++i) {
        V n = nrm[i - 1] - tan[i] * dot(nrm[i - 1], tan[i]);
        nrm[i] = normalize(n);
    }
    V end = nrm[segments - 1] - tan[0] * dot(nrm[segments - 1], tan[0]);
    end = normalize(end);
    const double twist = std::atan2(dot(cross(end, n0), tan[0]), dot(end, n0));
    std::string tmp = out + ".tmp";
    FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) {
        std::fprintf(stderr, "make_knot_mesh: cannot write %s\n", tmp.c_str());
        return 1;
    }
    std::fprintf(f, "# (%d,%d) torus knot tube, %d x %d, radius %g: closed and watertight\n", p, q,
                 segments, sides, radius);
    for (int i = 0; i < segments; ++i) {
        const double extra = twist * i / segments;
        const V b = cross(tan[i], nrm[i]);
        const V n = nrm[i] * std::cos(extra) + b * std::sin(extra);
        const V bb = cross(tan[i], n);
        for (int j = 0; j < sides; ++j) {
            const double a = 2 * M_PI * j / sides;
            const V pnt = c[i] + (n * std::cos(a) + bb * std::sin(a)) * radius;
            std::fprintf(f, "v %.6f %.6f %.6f\n", pnt.x, pnt.y, pnt.z);
        }
    }
    for (int i = 0; i < segments; ++i)
        for (int j = 0; j < sides; ++j) {
            const int a = i * sides + j + 1, b = i * sides + (j + 1) % sides + 1;
            const int c2 = ((i + 1) % segments) * sides + (j + 1) % sides + 1;
            const int d = ((i + 1) % segments) * sides + j + 1;
            std::fprintf(f, "f %d %d %d\nf %d %d %d\n", a, d, c2, a, c2, b);
        }
    if (std::fclose(f) != 0 || std::rename(tmp.c_str(), out.c_str()) != 0) {
        std::fprintf(stderr, "make_knot_mesh: cannot write %s\n", out.c_str());
        return 1;
    }
    std::printf("make_knot_mesh: wrote %s (%d vertices, %d triangles)\n", out.c_str(),
                segments * sides, 2 * segments * sides);
    return 0;
}
