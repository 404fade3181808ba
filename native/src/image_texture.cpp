#include "image_texture.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace tempera {

namespace {

Rgba operator*(float s, const Rgba& c) { return {s * c.r, s * c.g, s * c.b, s * c.a}; }
Rgba operator+(const Rgba& a, const Rgba& b) { return {a.r + b.r, a.g + b.g, a.b + b.b, a.a + b.a}; }

// Cycles' frac: the integer part by truncation, one less for negatives, so -2.0 gives
// (-3, 1.0). Kept exactly, because Closest picks its texel from it.
float split(float x, int* ix) {
    // Out of int's range (or NaN) the texel index would be undefined; 2^24 keeps it exact.
    x = std::isnan(x) ? 0.f : std::clamp(x, -16777216.f, 16777216.f);
    int i = int(x) - (x < 0.f ? 1 : 0);
    *ix = i;
    return x - float(i);
}

int wrap_periodic(int x, int n) {
    x %= n;
    return x < 0 ? x + n : x;
}

// Mirrored repeat: ... 1 0 | 0 1 2 ... n-1 | n-1 n-2 ...
int wrap_mirror(int x, int n) {
    int m = std::abs(x + (x < 0)) % (2 * n);
    return m >= n ? 2 * n - m - 1 : m;
}

// The uniform cubic B-spline weights of Cycles' bicubic filter, for the texels at
// offsets -1, 0, 1, 2 from the lower neighbour, at fraction t between 0 and 1.
void bspline_weights(float t, float w[4]) {
    w[0] = (((-1.f / 6.f) * t + 0.5f) * t - 0.5f) * t + (1.f / 6.f);
    w[1] = ((0.5f * t - 1.f) * t) * t + (2.f / 3.f);
    w[2] = ((-0.5f * t + 0.5f) * t + 0.5f) * t + (1.f / 6.f);
    w[3] = (1.f / 6.f) * t * t * t;
}

// Cycles' color_srgb_to_linear, exact (not its SSE approximation).
float srgb_to_linear(float c) {
    if (c < 0.04045f) return c < 0.f ? 0.f : c * (1.f / 12.92f);
    return std::pow((c + 0.055f) * (1.f / 1.055f), 2.4f);
}

}  // namespace

ImageTexture::ImageTexture(const float* texels, int width, int height, bool associated_alpha,
                           bool srgb_encoded, bool mipmaps)
    : associated_alpha_(associated_alpha), srgb_encoded_(srgb_encoded) {
    if (width <= 0 || height <= 0) throw std::invalid_argument("an image texture needs pixels");
    Level base{width, height, std::vector<float>(texels, texels + size_t(width) * height * 4)};
    for (float t : base.texels)
        if (!std::isfinite(t)) throw std::invalid_argument("an image texture has NaN or Inf pixels");
    levels_.push_back(std::move(base));
    if (mipmaps) build_mipmaps();
}

ImageTexture::ImageTexture(const uint8_t* texels, int width, int height, bool associated_alpha,
                           bool srgb_encoded, bool mipmaps)
    : associated_alpha_(associated_alpha), srgb_encoded_(srgb_encoded) {
    if (width <= 0 || height <= 0) throw std::invalid_argument("an image texture needs pixels");
    Level base{width, height, {}, std::vector<uint8_t>(texels, texels + size_t(width) * height * 4)};
    levels_.push_back(std::move(base));
    if (mipmaps) build_mipmaps();
}

void ImageTexture::build_mipmaps() {
    // Each level box-filters 2 x 2 texels of the one before; an odd side repeats its last
    // texel, a small bias at the far edge of odd-sized levels. Byte levels are filtered in
    // float from the exact level above and rounded once, so the error does not add up.
    const bool bytes = !levels_[0].bytes.empty();
    std::vector<float> exact, next;
    if (bytes) exact.assign(levels_[0].bytes.begin(), levels_[0].bytes.end());
    while (levels_.back().width > 1 || levels_.back().height > 1) {
        const Level& fine = levels_.back();
        const float* src = bytes ? exact.data() : fine.texels.data();
        Level coarse{std::max(1, (fine.width + 1) / 2), std::max(1, (fine.height + 1) / 2), {}, {}};
        size_t n = size_t(coarse.width) * coarse.height * 4;
        std::vector<float>& dst = bytes ? next : coarse.texels;
        dst.resize(n);
        for (int y = 0; y < coarse.height; ++y)
            for (int x = 0; x < coarse.width; ++x)
                for (int c = 0; c < 4; ++c) {
                    float sum = 0.f;
                    for (int dy = 0; dy < 2; ++dy)
                        for (int dx = 0; dx < 2; ++dx) {
                            int fx = std::min(2 * x + dx, fine.width - 1);
                            int fy = std::min(2 * y + dy, fine.height - 1);
                            sum += src[(size_t(fy) * fine.width + fx) * 4 + c];
                        }
                    dst[(size_t(y) * coarse.width + x) * 4 + c] = 0.25f * sum;
                }
        if (bytes) {
            coarse.bytes.resize(n);
            for (size_t k = 0; k < n; ++k) coarse.bytes[k] = uint8_t(std::lround(next[k]));
            exact.swap(next);
        }
        levels_.push_back(std::move(coarse));
    }
}

size_t ImageTexture::memory_bytes() const {
    size_t bytes = sizeof(*this);
    for (const Level& level : levels_)
        bytes += level.texels.capacity() * sizeof(float) + level.bytes.capacity();
    return bytes;
}

Rgba ImageTexture::finish(Rgba c, bool unassociate) const {
    if (unassociate && associated_alpha_ && c.a != 1.f && c.a != 0.f) {
        float inv = 1.f / c.a;
        c = {c.r * inv, c.g * inv, c.b * inv, c.a};
    }
    if (srgb_encoded_) c = {srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b), c.a};
    return c;
}

Rgba ImageTexture::lookup(float u, float v, Interpolation interpolation, Extension extension,
                          bool unassociate) const {
    return finish(sample(levels_[0], u, v, interpolation, extension), unassociate);
}

Rgba ImageTexture::lookup_filtered(float u, float v, float width, Interpolation interpolation,
                                   Extension extension, bool unassociate) const {
    float lambda = std::log2(width * float(std::max(this->width(), this->height())));
    if (!(lambda > 0.f) || levels_.size() == 1)
        return lookup(u, v, interpolation, extension, unassociate);
    // Below level 0 the image's own interpolation; coarser levels are smooth (B-spline for
    // Cubic and Smart, bilinear otherwise: Closest would alias exactly where filtering is for).
    Interpolation coarse = (interpolation == Interpolation::Cubic ||
                            interpolation == Interpolation::Smart)
                               ? Interpolation::Cubic
                               : Interpolation::Linear;
    int last = int(levels_.size()) - 1;
    if (lambda >= float(last)) return finish(sample(levels_[last], u, v, coarse, extension), unassociate);
    int l = int(lambda);
    float t = lambda - float(l);
    Rgba a = sample(levels_[l], u, v, l == 0 ? interpolation : coarse, extension);
    Rgba b = sample(levels_[l + 1], u, v, coarse, extension);
    return finish((1.f - t) * a + t * b, unassociate);
}

Rgba ImageTexture::sample(const Level& level, float u, float v, Interpolation interpolation,
                          Extension extension) const {
    const int w = level.width, h = level.height;
    // One texel, its indices wrapped by the extension; Clip reads transparent black outside.
    auto fetch = [&](int x, int y) -> Rgba {
        switch (extension) {
            case Extension::Repeat: x = wrap_periodic(x, w); y = wrap_periodic(y, h); break;
            case Extension::Extend: x = std::clamp(x, 0, w - 1); y = std::clamp(y, 0, h - 1); break;
            case Extension::Mirror: x = wrap_mirror(x, w); y = wrap_mirror(y, h); break;
            case Extension::Clip:
                if (x < 0 || y < 0 || x >= w || y >= h) return Rgba{};
                break;
        }
        size_t k = (size_t(y) * w + x) * 4;
        if (!level.bytes.empty()) {
            constexpr float kInv255 = 1.f / 255.f;
            const uint8_t* t = &level.bytes[k];
            return {t[0] * kInv255, t[1] * kInv255, t[2] * kInv255, t[3] * kInv255};
        }
        const float* t = &level.texels[k];
        return {t[0], t[1], t[2], t[3]};
    };
    int ix, iy;
    if (interpolation == Interpolation::Closest) {
        // The texel the point falls in: no half-pixel offset.
        split(u * float(w), &ix);
        split(v * float(h), &iy);
        return fetch(ix, iy);
    }
    // Linear and cubic filters centre their taps on texel centres, hence the -0.5.
    float tx = split(u * float(w) - 0.5f, &ix);
    float ty = split(v * float(h) - 0.5f, &iy);
    if (interpolation == Interpolation::Linear) {
        return (1.f - ty) * (1.f - tx) * fetch(ix, iy) + (1.f - ty) * tx * fetch(ix + 1, iy) +
               ty * (1.f - tx) * fetch(ix, iy + 1) + ty * tx * fetch(ix + 1, iy + 1);
    }
    float wx[4], wy[4];
    bspline_weights(tx, wx);
    bspline_weights(ty, wy);
    Rgba sum{};
    for (int j = 0; j < 4; ++j) {
        Rgba row = wx[0] * fetch(ix - 1, iy + j - 1) + wx[1] * fetch(ix, iy + j - 1) +
                   wx[2] * fetch(ix + 1, iy + j - 1) + wx[3] * fetch(ix + 2, iy + j - 1);
        sum = sum + wy[j] * row;
    }
    return sum;
}

}  // namespace tempera
