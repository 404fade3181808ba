// A material's node graph, compiled: a register machine over floats.
//
// Registers are floats; a vec3 (colour, vector, normal) is three consecutive registers and
// an RGBA ramp result four. The register file starts as `registers` (constants typed into
// sockets live there) and each instruction writes one result register range from up to
// three operand ranges. Programs are in SSA form: a register is written at most once, before
// any instruction reads it. That makes constant folding a single forward pass
// (fold()): an instruction whose operands are all known and which reads nothing of the
// shading point runs once at build time and disappears. A material without textures or
// varying inputs folds to no code at all and renders as constant lobes.
//
// The opcodes are typed (scalar vs per-lane vec3) and carry a `mode`: for Math the Blender
// operation, for Blend the colour mix mode, and so on. See docs/ARCHITECTURE.md.
#pragma once
#include <cstdint>
#include <string>
#include <utility>
#include <vector>
#include "image_texture.h"
#include "shading_point.h"

namespace tempera {

enum class Op : int32_t {
    Math,            // dst1 = math[mode](a1, b1, c1)
    MathVec,         // dst3 = math[mode] lane by lane (a3, b3, c3)
    Vector,          // vector_op[mode]; see VectorOp for the operand types
    Splat,           // dst3 = (a1, a1, a1)
    Combine,         // dst3 = (a1, b1, c1)
    Mix,             // dst1 = lerp(b1, c1, a1)
    MixVec,          // dst3 = lerp(b3, c3, a1)
    MixVecPerLane,   // dst3 = lerp(b3, c3, a3)
    Blend,           // dst3 = blend[mode](fac a1, colour b3, colour c3)
    HueSatVal,       // dst3 = the Hue/Saturation/Value node: (hue, sat, val) a3, fac b1, colour c3
    BrightContrast,  // dst3 = (colour a3, bright b1, contrast c1)
    Gamma,           // dst3 = (colour a3, gamma b1)
    ColorConvert,    // dst3 = convert[mode](a3)
    Luminance,       // dst1 = Rec. 709 luminance of a3 (RGB to BW; colour to float)
    Smoothstep,      // dst1 = smoothstep (mode 0) or smootherstep (mode 1) (edge0 a1, edge1 b1, x c1)
    Ramp,            // dst4 = Color Ramp lookup of a1 in table c (see ramp_lookup)
    Curves,          // dst3 = RGB Curves lookup of a3 in table c, channel by channel
    Input,           // dst = the shading point's input[mode]; a = variant (0 centre, 1 +dx, 2 +dy)
    Fresnel,         // dst1 = dielectric Fresnel (ior a1, normal b3)
    LayerWeight,     // dst2 = (fresnel, facing) (blend a1, normal b3)
    Bump,            // dst3 = bumped normal: heights a3 (centre, +dx, +dy), (strength, distance) b2,
                     //        normal c3; mode 1 inverts
    NormalMap,       // dst3 = normal from colour b3 at strength a1 in space[mode]
    ImageTexture,    // dst4 = textures[c] at uv a3; mode = interpolation | extension << 4,
                     //        | 256 to unassociate alpha (when the node's Alpha is used)
    // The procedural textures (native/src/procedural): a3 the vector, b the node's scalar
    // inputs in one register block; the node's settings are packed into mode (see
    // procedural_mode.h for the layouts).
    Checker,         // dst1 = Fac (b1 scale)
    Gradient,        // dst1 = Fac; mode = gradient type
    Noise,           // dst4 = (Fac, Color); b8 = w, scale, detail, roughness, lacunarity,
                     //        offset, gain, distortion
    Voronoi,         // dst9 = (Distance, Color, Position, W, Radius); b8 = w, scale, detail,
                     //        roughness, lacunarity, smoothness, exponent, randomness
    Wave,            // dst1 = Fac; b6 = scale, distortion, detail, detail scale,
                     //        detail roughness, phase
    Count
};

// Blender's Math node operations (ShaderNodeMath.operation), with Cycles' safe semantics.
enum class MathOp : int32_t {
    ADD, SUBTRACT, MULTIPLY, DIVIDE, MULTIPLY_ADD, POWER, LOGARITHM, SQRT, INVERSE_SQRT,
    ABSOLUTE, EXPONENT, MINIMUM, MAXIMUM, LESS_THAN, GREATER_THAN, SIGN, COMPARE, SMOOTH_MIN,
    SMOOTH_MAX, ROUND, FLOOR, CEIL, TRUNC, FRACT, MODULO, FLOORED_MODULO, WRAP, SNAP, PINGPONG,
    SINE, COSINE, TANGENT, ARCSINE, ARCCOSINE, ARCTANGENT, ARCTAN2, SINH, COSH, TANH, RADIANS,
    DEGREES, Count
};

// The Vector Math operations that are not lane by lane.
enum class VectorOp : int32_t {
    CROSS_PRODUCT,  // a3 x b3
    PROJECT,        // a3 onto b3
    REFLECT,        // a3 about the unit b3
    REFRACT,        // a3 through the unit b3, ior c1
    FACEFORWARD,    // a3 turned against c3 about b3
    NORMALIZE,      // a3
    SCALE,          // a3 * b1
    DOT_PRODUCT,    // dst1
    DISTANCE,       // dst1
    LENGTH,         // dst1
    Count
};

// The Mix node's colour blend modes (ShaderNodeMix.blend_type).
enum class BlendMode : int32_t {
    MIX, DARKEN, MULTIPLY, BURN, LIGHTEN, SCREEN, DODGE, ADD, OVERLAY, SOFT_LIGHT, LINEAR_LIGHT,
    DIFFERENCE, EXCLUSION, SUBTRACT, DIVIDE, HUE, SATURATION, COLOR, VALUE, Count
};

enum class ColorConvert : int32_t { RGB_TO_HSV, HSV_TO_RGB, RGB_TO_HSL, HSL_TO_RGB, Count };

// What an Input instruction reads, with its width.
enum class InputKind : int32_t {
    POSITION,       // 3
    NORMAL,         // 3: interpolated, facing wo
    TRUE_NORMAL,    // 3: geometric, facing wo
    INCOMING,       // 3: towards where the ray came from
    UV,             // 3: (u, v, 0)
    BACKFACING,     // 1
    IS_CAMERA_RAY,  // 1
    RAY_DEPTH,      // 1
    RAY_LENGTH,     // 1
    TANGENT,        // 3: Cycles' default tangent (normalised dPdu)
    REFLECTION,     // 3: the mirror direction of wo about the normal
    GENERATED,      // 3: the object-space position in the mesh's texture space ([0, 1] box)
    OBJECT,         // 3: the object-space position
    OBJECT_LOCATION,  // 3: Object Info: the instance's world location
    OBJECT_COLOR,     // 3: Object Info: the object's colour
    OBJECT_ALPHA,     // 1: Object Info: its alpha
    OBJECT_RANDOM,    // 1: Object Info: the instance's random number
    COLOR_ATTRIBUTE,        // 3: the mesh's render colour attribute, interpolated
    COLOR_ATTRIBUTE_ALPHA,  // 1: its alpha
    Count
};

enum class NormalSpace : int32_t { TANGENT, WORLD, Count };

struct Instruction {
    Op op = Op::Math;
    int32_t mode = 0;
    int32_t dst = 0, a = 0, b = 0, c = 0;
};

class ShadingProgram {
  public:
    std::vector<float> registers;     // the initial register file
    std::vector<Instruction> code;
    std::vector<float> tables;        // Color Ramp / RGB Curves tables, addressed by offset
    std::vector<ImageTexture*> textures;  // borrowed: the exporter's image cache owns them

    // Checks every operand range and the SSA order; throws std::invalid_argument naming
    // `owner` on a program the exporter got wrong.
    void validate(const std::string& owner) const;
    // Runs what does not depend on the shading point once, into `registers`, and drops it.
    void fold();
    // Drops the instructions no root register (reg, width) depends on: a node output that
    // nothing uses costs nothing per hit.
    void prune(const std::vector<std::pair<int, int>>& roots);
    bool is_constant(int reg, int width) const;
    bool reads_offsets() const { return reads_offsets_; }
    // Evaluates the code on `regs`, which the caller has filled from `registers`.
    void run(const ShadingPoint& sp, float* regs) const;

  private:
    std::vector<uint8_t> known_;      // per register: its value is in `registers` (after fold)
    bool reads_offsets_ = false;      // some Input reads the +dx / +dy variants (bump)
};

}  // namespace tempera
