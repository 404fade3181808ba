// An image texture as Cycles samples it: float RGBA texels, Cycles' pixel-centre, wrap and
// B-spline conventions, and a mipmapped lookup whose value changes smoothly with its footprint.
//
// Texel (x, y) covers [x, x+1) x [y, y+1) in pixel units, row 0 is v = 0 (Blender's bottom
// row), and u = x / width. Float images are stored as float32 RGBA: 16 bytes a texel, plus
// a third for the mipmaps (a 4096^2 image: 268 MB, 358 MB with mipmaps); float because the
// lookups must equal Cycles': half floats (11 significant bits) would move float images by
// up to 5e-4 and cost a conversion per fetch. 8-bit sRGB images are kept as bytes, as
// Cycles keeps them: 4 bytes a texel, their mipmaps bytes too (rounded box filters).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tempera {

struct Rgba {
    float r = 0, g = 0, b = 0, a = 0;
};

// Blender's Image Texture node settings, in Blender's enum order.
enum class Interpolation : int32_t { Linear = 0, Closest = 1, Cubic = 2, Smart = 3 };
enum class Extension : int32_t { Repeat = 0, Extend = 1, Clip = 2, Mirror = 3 };

class ImageTexture {
public:
    // texels: width x height x 4 floats, row 0 the bottom row, stored as given.
    // associated_alpha: the colour is premultiplied by alpha (Cycles filters images that
    //   way, except when alpha is data: channel packed, ignored, or Non-Color images).
    // srgb_encoded: the colour is sRGB-encoded and lookups decode it after filtering, as
    //   Cycles does with the 8-bit sRGB images it keeps as bytes.
    ImageTexture(const float* texels, int width, int height, bool associated_alpha,
                 bool srgb_encoded, bool mipmaps);
    // texels: width x height x 4 bytes, each the value times 255 (an 8-bit image).
    ImageTexture(const uint8_t* texels, int width, int height, bool associated_alpha,
                 bool srgb_encoded, bool mipmaps);
    bool stores_bytes() const { return !levels_[0].bytes.empty(); }

    int width() const { return levels_[0].width; }
    int height() const { return levels_[0].height; }
    int num_levels() const { return int(levels_.size()); }
    bool associated_alpha() const { return associated_alpha_; }
    bool srgb_encoded() const { return srgb_encoded_; }
    size_t memory_bytes() const;

    // Cycles' svm_image_texture: the texels interpolated at (u, v) (Smart is Cubic, as on
    // Cycles' CPU), divided by alpha when `unassociate` and the alpha is associated (Cycles
    // does so when the node's Alpha output is used), then sRGB-decoded if encoded.
    Rgba lookup(float u, float v, Interpolation interpolation, Extension extension,
                bool unassociate = false) const;

    // The lookup of an image filtered over a footprint of `width` in uv units (the size of
    // the pixel's cone or differential on the texture). Mip level lambda = log2(width * max
    // side); lambda <= 0 is the plain lookup, above it a trilinear blend of box-filtered
    // levels. Blending levels linearly in lambda makes the value continuous in the
    // footprint and in (u, v), so a Metropolis mutation that moves a vertex slightly
    // changes the texture slightly instead of jumping between aliased texels.
    Rgba lookup_filtered(float u, float v, float width, Interpolation interpolation,
                         Extension extension, bool unassociate = false) const;

private:
    struct Level {
        int width, height;
        std::vector<float> texels;   // width * height * 4, row-major, row 0 the bottom
        std::vector<uint8_t> bytes;  // or these, for an 8-bit image: value = byte / 255
    };
    void build_mipmaps();
    std::vector<Level> levels_;       // [0] the image, then each half the size, to 1 x 1
    bool associated_alpha_, srgb_encoded_;

    Rgba sample(const Level& level, float u, float v, Interpolation interpolation,
                Extension extension) const;
    Rgba finish(Rgba c, bool unassociate) const;
};

}  // namespace tempera
