#include "shading_program.h"

#include <stdexcept>

#include "color_ops.h"
#include "instance_info.h"
#include "procedural/checker_texture.h"
#include "procedural_mode.h"

namespace tempera {

namespace {

// Operand widths of one instruction (0: unused), and what else it reads.
struct Signature {
    int dst = 0, a = 0, b = 0, c = 0;
    bool reads_point = false;
    bool a_literal = false;  // `a` is a number, not a register (Input's variant)
    bool c_table = false;    // `c` is an offset into `tables`
};

int input_width(InputKind kind) {
    switch (kind) {
        case InputKind::BACKFACING: case InputKind::IS_CAMERA_RAY: case InputKind::RAY_DEPTH:
        case InputKind::RAY_LENGTH: case InputKind::OBJECT_ALPHA: case InputKind::OBJECT_RANDOM:
        case InputKind::COLOR_ATTRIBUTE_ALPHA:
            return 1;
        default:
            return 3;
    }
}

Signature signature(const Instruction& in) {
    switch (in.op) {
        case Op::Math: return {1, 1, 1, 1};
        case Op::MathVec: return {3, 3, 3, 3};
        case Op::Vector:
            switch (VectorOp(in.mode)) {
                case VectorOp::REFRACT: return {3, 3, 3, 1};
                case VectorOp::FACEFORWARD: return {3, 3, 3, 3};
                case VectorOp::NORMALIZE: return {3, 3, 0, 0};
                case VectorOp::SCALE: return {3, 3, 1, 0};
                case VectorOp::DOT_PRODUCT: case VectorOp::DISTANCE: return {1, 3, 3, 0};
                case VectorOp::LENGTH: return {1, 3, 0, 0};
                default: return {3, 3, 3, 0};
            }
        case Op::Splat: return {3, 1, 0, 0};
        case Op::Combine: return {3, 1, 1, 1};
        case Op::Mix: return {1, 1, 1, 1};
        case Op::MixVec: return {3, 1, 3, 3};
        case Op::MixVecPerLane: return {3, 3, 3, 3};
        case Op::Blend: return {3, 1, 3, 3};
        case Op::HueSatVal: return {3, 3, 1, 3};
        case Op::BrightContrast: return {3, 3, 1, 1};
        case Op::Gamma: return {3, 3, 1, 0};
        case Op::ColorConvert: return {3, 3, 0, 0};
        case Op::Luminance: return {1, 3, 0, 0};
        case Op::Smoothstep: return {1, 1, 1, 1};
        case Op::Ramp: { Signature s{4, 1, 0, 0}; s.c_table = true; return s; }
        case Op::Curves: { Signature s{3, 3, 0, 0}; s.c_table = true; return s; }
        case Op::Input: {
            Signature s{input_width(InputKind(in.mode)), 0, 0, 0, true};
            s.a_literal = true;
            return s;
        }
        case Op::Fresnel: return {1, 1, 3, 0, true};
        case Op::LayerWeight: return {2, 1, 3, 0, true};
        case Op::Bump: return {3, 3, 2, 3, true};
        case Op::NormalMap: return {3, 1, 3, 0, true};
        case Op::ImageTexture: return {4, 3, 0, 0, true};  // never folded: it reads a texture
        case Op::Checker: return {1, 3, 1, 0};
        case Op::Gradient: return {1, 3, 0, 0};
        case Op::Noise: return {4, 3, 8, 0};
        case Op::Voronoi: return {9, 3, 8, 0};
        case Op::Wave: return {1, 3, 6, 0};
        case Op::Count: break;
    }
    return {};
}

int mode_count(Op op) {
    switch (op) {
        case Op::Math: case Op::MathVec: return int(MathOp::Count);
        case Op::Vector: return int(VectorOp::Count);
        case Op::Blend: return int(BlendMode::Count);
        case Op::ColorConvert: return int(ColorConvert::Count);
        case Op::Input: return int(InputKind::Count);
        case Op::NormalMap: return int(NormalSpace::Count);
        case Op::Smoothstep: case Op::Bump: return 2;
        case Op::ImageTexture: return 512;
        case Op::Gradient: return kGradientModes;
        case Op::Noise: return NoiseMode::kCount;
        case Op::Voronoi: return VoronoiMode::kCount;
        case Op::Wave: return WaveMode::kCount;
        default: return 1;
    }
}

constexpr int kRampHeader = 2;    // size, interpolate
constexpr int kCurvesHeader = 3;  // size, min_x, range_x (extrapolation is always on)

float safe_divide(float a, float b) { return b != 0.f ? a / b : 0.f; }
float fract(float a) { return a - std::floor(a); }
float wrap(float value, float max, float min) {
    float range = max - min;
    return range != 0.f ? value - range * std::floor((value - min) / range) : min;
}
float smooth_min(float a, float b, float k) {
    if (k == 0.f) return std::min(a, b);
    float h = std::max(k - std::fabs(a - b), 0.f) / k;
    return std::min(a, b) - h * h * h * k * (1.f / 6.f);
}

// Cycles' svm_math: every operation is total (no NaN from a domain error).
float math(MathOp op, float a, float b, float c) {
    switch (op) {
        case MathOp::ADD: return a + b;
        case MathOp::SUBTRACT: return a - b;
        case MathOp::MULTIPLY: return a * b;
        case MathOp::DIVIDE: return safe_divide(a, b);
        case MathOp::MULTIPLY_ADD: return a * b + c;
        case MathOp::POWER:
            if (a < 0.f && b != std::floor(b)) return 0.f;
            return std::pow(a, b);
        case MathOp::LOGARITHM: return (a > 0.f && b > 0.f) ? std::log(a) / std::log(b) : 0.f;
        case MathOp::SQRT: return a > 0.f ? std::sqrt(a) : 0.f;
        case MathOp::INVERSE_SQRT: return a > 0.f ? 1.f / std::sqrt(a) : 0.f;
        case MathOp::ABSOLUTE: return std::fabs(a);
        case MathOp::EXPONENT: return std::exp(a);
        case MathOp::MINIMUM: return std::fmin(a, b);
        case MathOp::MAXIMUM: return std::fmax(a, b);
        case MathOp::LESS_THAN: return a < b ? 1.f : 0.f;
        case MathOp::GREATER_THAN: return a > b ? 1.f : 0.f;
        case MathOp::SIGN: return a > 0.f ? 1.f : (a < 0.f ? -1.f : 0.f);
        case MathOp::COMPARE: return std::fabs(a - b) <= std::max(c, 1e-5f) ? 1.f : 0.f;
        case MathOp::SMOOTH_MIN: return smooth_min(a, b, c);
        case MathOp::SMOOTH_MAX: return -smooth_min(-a, -b, c);
        case MathOp::ROUND: return std::floor(a + 0.5f);
        case MathOp::FLOOR: return std::floor(a);
        case MathOp::CEIL: return std::ceil(a);
        case MathOp::TRUNC: return a >= 0.f ? std::floor(a) : std::ceil(a);
        case MathOp::FRACT: return fract(a);
        case MathOp::MODULO: return b != 0.f ? std::fmod(a, b) : 0.f;
        case MathOp::FLOORED_MODULO: return b != 0.f ? a - std::floor(a / b) * b : 0.f;
        case MathOp::WRAP: return wrap(a, b, c);
        case MathOp::SNAP: return std::floor(safe_divide(a, b)) * b;
        case MathOp::PINGPONG:
            return b != 0.f ? std::fabs(fract((a - b) / (b * 2.f)) * b * 2.f - b) : 0.f;
        case MathOp::SINE: return std::sin(a);
        case MathOp::COSINE: return std::cos(a);
        case MathOp::TANGENT: return std::tan(a);
        case MathOp::ARCSINE: return std::asin(std::min(std::max(a, -1.f), 1.f));
        case MathOp::ARCCOSINE: return std::acos(std::min(std::max(a, -1.f), 1.f));
        case MathOp::ARCTANGENT: return std::atan(a);
        case MathOp::ARCTAN2: return std::atan2(a, b);
        case MathOp::SINH: return std::sinh(a);
        case MathOp::COSH: return std::cosh(a);
        case MathOp::TANH: return std::tanh(a);
        case MathOp::RADIANS: return a * (kPi / 180.f);
        case MathOp::DEGREES: return a * (180.f / kPi);
        case MathOp::Count: break;
    }
    return 0.f;
}

Vec3 safe_normalize(const Vec3& v) {
    float len = length(v);
    return len > 0.f ? v / len : Vec3(0.f);
}

Vec3 refract_vector(const Vec3& i, const Vec3& n, float eta) {
    float ni = dot(n, i);
    float k = 1.f - eta * eta * (1.f - ni * ni);
    return k < 0.f ? Vec3(0.f) : i * eta - n * (eta * ni + std::sqrt(k));
}

// The Vector Math operations that mix lanes; writes 1 or 3 floats to dst.
void vector_op(VectorOp op, const float* a, const float* b, const float* c, float* dst) {
    Vec3 va = load3(a), vb = b ? load3(b) : Vec3(0.f), r;
    switch (op) {
        case VectorOp::CROSS_PRODUCT: r = cross(va, vb); break;
        case VectorOp::PROJECT: {
            float len_sq = dot(vb, vb);
            r = len_sq != 0.f ? vb * (dot(va, vb) / len_sq) : Vec3(0.f);
            break;
        }
        case VectorOp::REFLECT: {
            Vec3 n = safe_normalize(vb);
            r = va - n * (2.f * dot(n, va));
            break;
        }
        case VectorOp::REFRACT: r = refract_vector(va, safe_normalize(vb), c[0]); break;
        case VectorOp::FACEFORWARD: r = dot(load3(c), vb) < 0.f ? va : -va; break;
        case VectorOp::NORMALIZE: r = safe_normalize(va); break;
        case VectorOp::SCALE: r = va * b[0]; break;
        case VectorOp::DOT_PRODUCT: dst[0] = dot(va, vb); return;
        case VectorOp::DISTANCE: dst[0] = length(va - vb); return;
        case VectorOp::LENGTH: dst[0] = length(va); return;
        case VectorOp::Count: break;
    }
    dst[0] = r.x; dst[1] = r.y; dst[2] = r.z;
}

void store3(float* dst, const Vec3& v) { dst[0] = v.x; dst[1] = v.y; dst[2] = v.z; }

// Cycles' rgb_ramp_lookup on a table of `size` RGBA rows; f is in table units [0, 1].
void ramp_lookup(const float* rows, int size, float f, bool interpolate, bool extrapolate,
                 float* out) {
    if (extrapolate && (f < 0.f || f > 1.f)) {
        const float* end = f < 0.f ? rows : rows + 4 * (size - 1);
        const float* inner = f < 0.f ? rows + 4 : rows + 4 * (size - 2);
        float steps = (f < 0.f ? -f : f - 1.f) * float(size - 1);
        for (int k = 0; k < 4; ++k) out[k] = end[k] + (end[k] - inner[k]) * steps;
        return;
    }
    f = clamp01(f) * float(size - 1);
    if (!(f == f)) f = 0.f;  // NaN input: the first entry, as a clamp would give
    int i = std::min(std::max(int(f), 0), size - 1);
    float t = f - float(i);
    const float* r0 = rows + 4 * i;
    if (interpolate && t > 0.f && i + 1 < size) {
        const float* r1 = r0 + 4;
        for (int k = 0; k < 4; ++k) out[k] = (1.f - t) * r0[k] + t * r1[k];
    } else {
        for (int k = 0; k < 4; ++k) out[k] = r0[k];
    }
}

// Cycles' svm_node_set_bump, with dP.dx, dP.dy the two tangent-plane offsets.
Vec3 bump(const ShadingPoint& sp, const float* h, float strength, float distance,
          const Vec3& normal_in, bool invert) {
    Vec3 rx = cross(sp.dp_dy, normal_in), ry = cross(normal_in, sp.dp_dx);
    float det = dot(sp.dp_dx, rx);
    Vec3 surfgrad = rx * (h[1] - h[0]) + ry * (h[2] - h[0]);
    float scale = invert ? -distance : distance;
    strength = std::max(strength, 0.f);
    float sign = det > 0.f ? 1.f : (det < 0.f ? -1.f : 0.f);
    Vec3 n = safe_normalize(normal_in * std::fabs(det) - surfgrad * (scale * sign));
    if (is_black(n)) return normal_in;
    return normalize(n * strength + normal_in * (1.f - strength));
}

Vec3 normal_map(const ShadingPoint& sp, NormalSpace space, float strength, const Vec3& color) {
    Vec3 n;
    if (space == NormalSpace::TANGENT) {
        Vec3 c = color * 2.f - Vec3(1.f);
        Vec3 t = sp.uv_tangent;
        Vec3 b = cross(sp.ns, t) * sp.uv_sign;
        n = t * c.x + b * c.y + sp.ns * c.z;
    } else {
        // World space: the colour is the normal itself; face it to the side of wo like N.
        n = sp.backfacing ? -color : color;
    }
    n = safe_normalize(n);
    if (is_black(n)) return sp.ns;
    if (strength != 1.f) n = safe_normalize(sp.ns + (n - sp.ns) * std::max(strength, 0.f));
    return is_black(n) ? sp.ns : n;
}

void read_input(const ShadingPoint& sp, InputKind kind, int variant, float* dst) {
    switch (kind) {
        case InputKind::POSITION: {
            Vec3 p = sp.p + (variant == 1 ? sp.dp_dx : variant == 2 ? sp.dp_dy : Vec3(0.f));
            store3(dst, p);
            return;
        }
        case InputKind::UV: {
            float du = variant == 1 ? sp.du_dx : variant == 2 ? sp.du_dy : 0.f;
            float dv = variant == 1 ? sp.dv_dx : variant == 2 ? sp.dv_dy : 0.f;
            store3(dst, Vec3(sp.u + du, sp.v + dv, 0.f));
            return;
        }
        case InputKind::NORMAL: store3(dst, sp.ns); return;
        case InputKind::TRUE_NORMAL: store3(dst, sp.ng); return;
        case InputKind::INCOMING: store3(dst, sp.wo); return;
        case InputKind::BACKFACING: dst[0] = sp.backfacing ? 1.f : 0.f; return;
        case InputKind::IS_CAMERA_RAY: dst[0] = sp.depth == 0 ? 1.f : 0.f; return;
        case InputKind::RAY_DEPTH: dst[0] = float(sp.depth); return;
        case InputKind::RAY_LENGTH: dst[0] = sp.ray_length; return;
        case InputKind::TANGENT: store3(dst, safe_normalize(sp.dpdu)); return;
        case InputKind::REFLECTION: store3(dst, sp.ns * (2.f * dot(sp.ns, sp.wo)) - sp.wo); return;
        case InputKind::OBJECT_LOCATION: case InputKind::OBJECT_COLOR:
        case InputKind::OBJECT_ALPHA: case InputKind::OBJECT_RANDOM: {
            int column = kind == InputKind::OBJECT_LOCATION ? kInstanceLocation
                         : kind == InputKind::OBJECT_RANDOM ? kInstanceRandom
                         : kind == InputKind::OBJECT_ALPHA ? kInstanceColor + 3 : kInstanceColor;
            int width = input_width(kind);
            for (int k = 0; k < width; ++k) dst[k] = sp.instance_info ? sp.instance_info[column + k] : 0.f;
            return;
        }
        case InputKind::COLOR_ATTRIBUTE: store3(dst, load3(sp.color)); return;
        case InputKind::COLOR_ATTRIBUTE_ALPHA: dst[0] = sp.color[3]; return;
        case InputKind::OBJECT: case InputKind::GENERATED: {
            if (!sp.texture_coords[0]) { store3(dst, Vec3(0.f)); return; }
            int k = kind == InputKind::OBJECT ? 0 : 3;
            float b1 = sp.b1 + (variant == 1 ? sp.db1_dx : variant == 2 ? sp.db1_dy : 0.f);
            float b2 = sp.b2 + (variant == 1 ? sp.db2_dx : variant == 2 ? sp.db2_dy : 0.f);
            Vec3 c0 = load3(sp.texture_coords[0] + k), c1 = load3(sp.texture_coords[1] + k),
                 c2 = load3(sp.texture_coords[2] + k);
            store3(dst, c0 * (1.f - b1 - b2) + c1 * b1 + c2 * b2);
            return;
        }
        case InputKind::Count: break;
    }
}

// Cycles' fresnel_dielectric_cos for the Fresnel and Layer Weight nodes.
float fresnel_node(float cosi, float eta) {
    float c = std::fabs(cosi);
    float g = eta * eta - 1.f + c * c;
    if (g <= 0.f) return 1.f;
    g = std::sqrt(g);
    float a = (g - c) / (g + c);
    float b = (c * (g + c) - 1.f) / (c * (g - c) + 1.f);
    return 0.5f * a * a * (1.f + b * b);
}

void image_lookup(const Instruction& in, const ImageTexture& texture, const float* uv, float* d) {
    auto interpolation = Interpolation(in.mode & 15);
    auto extension = Extension((in.mode >> 4) & 15);
    Rgba c = texture.lookup(uv[0], uv[1], interpolation, extension, (in.mode & 256) != 0);
    d[0] = c.r; d[1] = c.g; d[2] = c.b; d[3] = c.a;
}

void execute(const Instruction& in, const ShadingPoint& sp, const float* tables,
             ImageTexture* const* textures, float* r) {
    float* d = r + in.dst;
    const float* a = r + in.a;
    const float* b = r + in.b;
    const float* c = r + in.c;
    switch (in.op) {
        case Op::Math: d[0] = math(MathOp(in.mode), a[0], b[0], c[0]); return;
        case Op::MathVec:
            for (int k = 0; k < 3; ++k) d[k] = math(MathOp(in.mode), a[k], b[k], c[k]);
            return;
        case Op::Vector: vector_op(VectorOp(in.mode), a, b, c, d); return;
        case Op::Splat: d[0] = d[1] = d[2] = a[0]; return;
        case Op::Combine: { float x = a[0], y = b[0], z = c[0]; d[0] = x; d[1] = y; d[2] = z; return; }
        case Op::Mix: d[0] = (1.f - a[0]) * b[0] + a[0] * c[0]; return;
        case Op::MixVec:
            for (int k = 0; k < 3; ++k) d[k] = (1.f - a[0]) * b[k] + a[0] * c[k];
            return;
        case Op::MixVecPerLane:
            for (int k = 0; k < 3; ++k) d[k] = (1.f - a[k]) * b[k] + a[k] * c[k];
            return;
        case Op::Blend: store3(d, blend(BlendMode(in.mode), a[0], load3(b), load3(c))); return;
        case Op::HueSatVal: store3(d, hue_sat_val(load3(a), b[0], load3(c))); return;
        case Op::BrightContrast: store3(d, bright_contrast(load3(a), b[0], c[0])); return;
        case Op::Gamma:
            for (int k = 0; k < 3; ++k) d[k] = a[k] > 0.f ? std::pow(a[k], b[0]) : a[k];
            return;
        case Op::ColorConvert: store3(d, color_convert(ColorConvert(in.mode), load3(a))); return;
        case Op::Luminance: d[0] = luminance(load3(a)); return;
        case Op::Smoothstep: {
            float t = clamp01(safe_divide(c[0] - a[0], b[0] - a[0]));
            if (a[0] == b[0]) t = c[0] < a[0] ? 0.f : 1.f;
            d[0] = in.mode == 0 ? t * t * (3.f - 2.f * t) : t * t * t * (t * (t * 6.f - 15.f) + 10.f);
            return;
        }
        case Op::Ramp: {
            const float* t = tables + in.c;
            ramp_lookup(t + kRampHeader, int(t[0]), a[0], t[1] != 0.f, false, d);
            return;
        }
        case Op::Curves: {
            const float* t = tables + in.c;
            float out[4];
            Vec3 col = load3(a);
            for (int k = 0; k < 3; ++k) {
                ramp_lookup(t + kCurvesHeader, int(t[0]), (col[k] - t[1]) * t[2], true, true, out);
                d[k] = out[k];
            }
            return;
        }
        case Op::Input: read_input(sp, InputKind(in.mode), in.a, d); return;
        case Op::Fresnel: {
            Vec3 n = load3(b);
            float eta = std::max(a[0], 1e-5f);
            d[0] = fresnel_node(dot(sp.wo, n), sp.backfacing ? 1.f / eta : eta);
            return;
        }
        case Op::LayerWeight: {
            Vec3 n = load3(b);
            float eta = std::max(1.f - a[0], 1e-5f);
            float cosi = dot(sp.wo, n);
            float fr = fresnel_node(cosi, sp.backfacing ? eta : 1.f / eta);
            float facing = std::fabs(cosi);
            if (a[0] != 0.5f) {
                float blend_ = std::min(std::max(a[0], 0.f), 1.f - 1e-5f);
                float exponent = blend_ < 0.5f ? 2.f * blend_ : 0.5f / (1.f - blend_);
                facing = std::pow(facing, exponent);
            }
            d[0] = fr;
            d[1] = 1.f - facing;
            return;
        }
        case Op::Bump: store3(d, bump(sp, a, b[0], b[1], load3(c), in.mode == 1)); return;
        case Op::NormalMap: store3(d, normal_map(sp, NormalSpace(in.mode), a[0], load3(b))); return;
        case Op::ImageTexture: image_lookup(in, *textures[in.c], a, d); return;
        case Op::Checker: d[0] = procedural::checker_texture(load3(a), b[0]); return;
        case Op::Gradient:
            d[0] = procedural::gradient_texture(load3(a), procedural::GradientType(in.mode));
            return;
        case Op::Noise: {
            NoiseMode m = NoiseMode::decode(in.mode);
            procedural::NoiseParams q{m.dimensions, m.type, m.normalize, b[1], b[2], b[3], b[4],
                                      b[5], b[6], b[7]};
            procedural::NoiseResult n = procedural::noise_texture(load3(a), b[0], q, m.color);
            d[0] = n.fac;
            store3(d + 1, m.color ? n.color : Vec3(0.f));
            return;
        }
        case Op::Voronoi: {
            VoronoiMode m = VoronoiMode::decode(in.mode);
            procedural::VoronoiParams q{m.dimensions, m.feature, m.metric, m.normalize, b[1],
                                        b[2], b[3], b[4], b[5], b[6], b[7]};
            procedural::VoronoiResult v = procedural::voronoi_texture(load3(a), b[0], q);
            d[0] = v.distance;
            store3(d + 1, v.color);
            store3(d + 4, v.position);
            d[7] = v.w;
            d[8] = v.radius;
            return;
        }
        case Op::Wave: {
            WaveMode m = WaveMode::decode(in.mode);
            procedural::WaveParams q{m.type, m.bands, m.rings, m.profile, b[0], b[1], b[2], b[3],
                                     b[4], b[5]};
            d[0] = procedural::wave_texture(load3(a), q);
            return;
        }
        case Op::Count: return;
    }
}

}  // namespace

void ShadingProgram::validate(const std::string& owner) const {
    auto fail = [&](const std::string& why) {
        throw std::invalid_argument(owner + ": shading program: " + why);
    };
    const int n = int(registers.size());
    std::vector<uint8_t> written(n, 0), read_before(n, 0);
    auto check = [&](int reg, int width, bool is_dst) {
        if (width == 0) return;
        if (reg < 0 || reg + width > n) fail("a register operand is out of range");
        for (int k = 0; k < width; ++k) {
            if (is_dst && (written[reg + k] || read_before[reg + k]))
                fail("a register is written twice or after it is read");
            if (is_dst) written[reg + k] = 1;
            else read_before[reg + k] = 1;
        }
    };
    for (const Instruction& in : code) {
        if (int(in.op) < 0 || in.op >= Op::Count) fail("unknown opcode");
        if (in.mode < 0 || in.mode >= mode_count(in.op)) fail("unknown operation mode");
        if ((in.op == Op::Noise && !NoiseMode::decode(in.mode).valid()) ||
            (in.op == Op::Voronoi && !VoronoiMode::decode(in.mode).valid()) ||
            (in.op == Op::Wave && !WaveMode::decode(in.mode).valid()))
            fail("unknown texture setting");
        Signature s = signature(in);
        if (s.a_literal) {
            if (in.a < 0 || in.a > 2) fail("an input variant is out of range");
        } else {
            check(in.a, s.a, false);
        }
        check(in.b, s.b, false);
        if (in.op == Op::ImageTexture) {
            if (in.c < 0 || size_t(in.c) >= textures.size() || textures[in.c] == nullptr)
                fail("an image texture index is out of range");
            if ((in.mode & 15) > int(Interpolation::Smart) || ((in.mode >> 4) & 15) > int(Extension::Mirror))
                fail("unknown image interpolation or extension");
        } else if (s.c_table) {
            int header = in.op == Op::Ramp ? kRampHeader : kCurvesHeader;
            if (in.c < 0 || size_t(in.c) + header > tables.size()) fail("a table is out of range");
            float size = tables[in.c];
            if (!(size >= 2.f) || size_t(in.c) + header + 4 * size_t(size) > tables.size())
                fail("a table is out of range");
        } else {
            check(in.c, s.c, false);
        }
        check(in.dst, s.dst, true);
    }
}

void ShadingProgram::fold() {
    const int n = int(registers.size());
    known_.assign(n, 1);
    for (const Instruction& in : code) {
        Signature s = signature(in);
        for (int k = 0; k < s.dst; ++k) known_[in.dst + k] = 0;
    }
    auto all_known = [&](int reg, int width) {
        for (int k = 0; k < width; ++k)
            if (!known_[reg + k]) return false;
        return true;
    };
    ShadingPoint nowhere;  // never read: folded instructions do not read the point
    std::vector<Instruction> kept;
    reads_offsets_ = false;
    for (const Instruction& in : code) {
        Signature s = signature(in);
        bool constant = !s.reads_point && all_known(in.a, s.a) && all_known(in.b, s.b) &&
                        (s.c_table || all_known(in.c, s.c));
        if (constant) {
            execute(in, nowhere, tables.data(), textures.data(), registers.data());
            for (int k = 0; k < s.dst; ++k) known_[in.dst + k] = 1;
        } else {
            kept.push_back(in);
            if (in.op == Op::Input && in.a != 0) reads_offsets_ = true;
        }
    }
    code.swap(kept);
}

void ShadingProgram::prune(const std::vector<std::pair<int, int>>& roots) {
    std::vector<uint8_t> live(registers.size(), 0);
    for (auto [reg, width] : roots)
        for (int k = 0; k < width; ++k) live[reg + k] = 1;
    auto mark = [&](int reg, int width) {
        for (int k = 0; k < width; ++k) live[reg + k] = 1;
    };
    std::vector<Instruction> kept;
    for (auto it = code.rbegin(); it != code.rend(); ++it) {
        Signature s = signature(*it);
        bool needed = false;
        for (int k = 0; k < s.dst; ++k) needed |= live[it->dst + k] != 0;
        if (!needed) continue;
        if (!s.a_literal) mark(it->a, s.a);
        mark(it->b, s.b);
        if (!s.c_table) mark(it->c, s.c);
        kept.push_back(*it);
    }
    code.assign(kept.rbegin(), kept.rend());
    reads_offsets_ = false;
    for (const Instruction& in : code) reads_offsets_ |= in.op == Op::Input && in.a != 0;
}

bool ShadingProgram::is_constant(int reg, int width) const {
    for (int k = 0; k < width; ++k)
        if (size_t(reg + k) >= known_.size() || !known_[reg + k]) return false;
    return true;
}

void ShadingProgram::run(const ShadingPoint& sp, float* regs) const {
    for (const Instruction& in : code) execute(in, sp, tables.data(), textures.data(), regs);
}

}  // namespace tempera
