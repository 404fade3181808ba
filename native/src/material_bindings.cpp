#include "material_bindings.h"

#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <array>

#include "instance_info.h"
#include "procedural/hash.h"
#include "material.h"
#include "procedural_mode.h"
#include "shading_program.h"

namespace nb = nanobind;

namespace tempera {

namespace {

// Binds an enum whose C++ names are the names Python (and Blender) use.
#define TEMPERA_VALUE(E, name) .value(#name, E::name)

Vec3 vec(const std::array<float, 3>& a) { return {a[0], a[1], a[2]}; }

}  // namespace

void bind_materials(nb::module_& m) {
    nb::enum_<Op>(m, "Op")
        TEMPERA_VALUE(Op, Math) TEMPERA_VALUE(Op, MathVec) TEMPERA_VALUE(Op, Vector)
        TEMPERA_VALUE(Op, Splat) TEMPERA_VALUE(Op, Combine) TEMPERA_VALUE(Op, Mix)
        TEMPERA_VALUE(Op, MixVec) TEMPERA_VALUE(Op, MixVecPerLane) TEMPERA_VALUE(Op, Blend)
        TEMPERA_VALUE(Op, HueSatVal) TEMPERA_VALUE(Op, BrightContrast) TEMPERA_VALUE(Op, Gamma)
        TEMPERA_VALUE(Op, ColorConvert) TEMPERA_VALUE(Op, Luminance) TEMPERA_VALUE(Op, Smoothstep)
        TEMPERA_VALUE(Op, Ramp) TEMPERA_VALUE(Op, Curves) TEMPERA_VALUE(Op, Input)
        TEMPERA_VALUE(Op, Fresnel) TEMPERA_VALUE(Op, LayerWeight) TEMPERA_VALUE(Op, Bump)
        TEMPERA_VALUE(Op, NormalMap) TEMPERA_VALUE(Op, ImageTexture)
        TEMPERA_VALUE(Op, Checker) TEMPERA_VALUE(Op, Gradient) TEMPERA_VALUE(Op, Noise)
        TEMPERA_VALUE(Op, Voronoi) TEMPERA_VALUE(Op, Wave);
    nb::enum_<MathOp>(m, "MathOp")
        TEMPERA_VALUE(MathOp, ADD) TEMPERA_VALUE(MathOp, SUBTRACT) TEMPERA_VALUE(MathOp, MULTIPLY)
        TEMPERA_VALUE(MathOp, DIVIDE) TEMPERA_VALUE(MathOp, MULTIPLY_ADD) TEMPERA_VALUE(MathOp, POWER)
        TEMPERA_VALUE(MathOp, LOGARITHM) TEMPERA_VALUE(MathOp, SQRT) TEMPERA_VALUE(MathOp, INVERSE_SQRT)
        TEMPERA_VALUE(MathOp, ABSOLUTE) TEMPERA_VALUE(MathOp, EXPONENT) TEMPERA_VALUE(MathOp, MINIMUM)
        TEMPERA_VALUE(MathOp, MAXIMUM) TEMPERA_VALUE(MathOp, LESS_THAN) TEMPERA_VALUE(MathOp, GREATER_THAN)
        TEMPERA_VALUE(MathOp, SIGN) TEMPERA_VALUE(MathOp, COMPARE) TEMPERA_VALUE(MathOp, SMOOTH_MIN)
        TEMPERA_VALUE(MathOp, SMOOTH_MAX) TEMPERA_VALUE(MathOp, ROUND) TEMPERA_VALUE(MathOp, FLOOR)
        TEMPERA_VALUE(MathOp, CEIL) TEMPERA_VALUE(MathOp, TRUNC) TEMPERA_VALUE(MathOp, FRACT)
        TEMPERA_VALUE(MathOp, MODULO) TEMPERA_VALUE(MathOp, FLOORED_MODULO) TEMPERA_VALUE(MathOp, WRAP)
        TEMPERA_VALUE(MathOp, SNAP) TEMPERA_VALUE(MathOp, PINGPONG) TEMPERA_VALUE(MathOp, SINE)
        TEMPERA_VALUE(MathOp, COSINE) TEMPERA_VALUE(MathOp, TANGENT) TEMPERA_VALUE(MathOp, ARCSINE)
        TEMPERA_VALUE(MathOp, ARCCOSINE) TEMPERA_VALUE(MathOp, ARCTANGENT) TEMPERA_VALUE(MathOp, ARCTAN2)
        TEMPERA_VALUE(MathOp, SINH) TEMPERA_VALUE(MathOp, COSH) TEMPERA_VALUE(MathOp, TANH)
        TEMPERA_VALUE(MathOp, RADIANS) TEMPERA_VALUE(MathOp, DEGREES);
    nb::enum_<VectorOp>(m, "VectorOp")
        TEMPERA_VALUE(VectorOp, CROSS_PRODUCT) TEMPERA_VALUE(VectorOp, PROJECT)
        TEMPERA_VALUE(VectorOp, REFLECT) TEMPERA_VALUE(VectorOp, REFRACT)
        TEMPERA_VALUE(VectorOp, FACEFORWARD) TEMPERA_VALUE(VectorOp, NORMALIZE)
        TEMPERA_VALUE(VectorOp, SCALE) TEMPERA_VALUE(VectorOp, DOT_PRODUCT)
        TEMPERA_VALUE(VectorOp, DISTANCE) TEMPERA_VALUE(VectorOp, LENGTH);
    nb::enum_<BlendMode>(m, "BlendMode")
        TEMPERA_VALUE(BlendMode, MIX) TEMPERA_VALUE(BlendMode, DARKEN) TEMPERA_VALUE(BlendMode, MULTIPLY)
        TEMPERA_VALUE(BlendMode, BURN) TEMPERA_VALUE(BlendMode, LIGHTEN) TEMPERA_VALUE(BlendMode, SCREEN)
        TEMPERA_VALUE(BlendMode, DODGE) TEMPERA_VALUE(BlendMode, ADD) TEMPERA_VALUE(BlendMode, OVERLAY)
        TEMPERA_VALUE(BlendMode, SOFT_LIGHT) TEMPERA_VALUE(BlendMode, LINEAR_LIGHT)
        TEMPERA_VALUE(BlendMode, DIFFERENCE) TEMPERA_VALUE(BlendMode, EXCLUSION)
        TEMPERA_VALUE(BlendMode, SUBTRACT) TEMPERA_VALUE(BlendMode, DIVIDE) TEMPERA_VALUE(BlendMode, HUE)
        TEMPERA_VALUE(BlendMode, SATURATION) TEMPERA_VALUE(BlendMode, COLOR) TEMPERA_VALUE(BlendMode, VALUE);
    nb::enum_<ColorConvert>(m, "ColorConvert")
        TEMPERA_VALUE(ColorConvert, RGB_TO_HSV) TEMPERA_VALUE(ColorConvert, HSV_TO_RGB)
        TEMPERA_VALUE(ColorConvert, RGB_TO_HSL) TEMPERA_VALUE(ColorConvert, HSL_TO_RGB);
    nb::enum_<InputKind>(m, "InputKind")
        TEMPERA_VALUE(InputKind, POSITION) TEMPERA_VALUE(InputKind, NORMAL)
        TEMPERA_VALUE(InputKind, TRUE_NORMAL) TEMPERA_VALUE(InputKind, INCOMING)
        TEMPERA_VALUE(InputKind, UV) TEMPERA_VALUE(InputKind, BACKFACING)
        TEMPERA_VALUE(InputKind, IS_CAMERA_RAY) TEMPERA_VALUE(InputKind, RAY_DEPTH)
        TEMPERA_VALUE(InputKind, RAY_LENGTH) TEMPERA_VALUE(InputKind, TANGENT)
        TEMPERA_VALUE(InputKind, REFLECTION) TEMPERA_VALUE(InputKind, GENERATED)
        TEMPERA_VALUE(InputKind, OBJECT) TEMPERA_VALUE(InputKind, OBJECT_LOCATION)
        TEMPERA_VALUE(InputKind, OBJECT_COLOR) TEMPERA_VALUE(InputKind, OBJECT_ALPHA)
        TEMPERA_VALUE(InputKind, OBJECT_RANDOM) TEMPERA_VALUE(InputKind, COLOR_ATTRIBUTE)
        TEMPERA_VALUE(InputKind, COLOR_ATTRIBUTE_ALPHA);
    nb::enum_<InstanceInfo>(m, "InstanceInfo", "Columns of SceneData.instance_info (instance_info.h).")
        .value("LOCATION", kInstanceLocation).value("COLOR", kInstanceColor)
        .value("RANDOM", kInstanceRandom).value("WIDTH", kInstanceInfoWidth);
    m.def("object_random_id", [](const std::string& name) {
        // Cycles' id of an object that is not an instance: its name's string hash
        // (h = 37 h + byte), then lookup3 of (h, 0).
        uint32_t h = 0;
        for (unsigned char ch : name) h = h * 37u + ch;
        return procedural::hash_uint(h, 0u);
    }, nb::arg("name"), "The random id Cycles gives a real (not instanced) object, from its name.");
    // The procedural texture nodes' settings as an instruction mode (procedural_mode.h); the
    // enums are those of _core.procedural.
    m.def("noise_mode", [](int dimensions, procedural::NoiseType type, bool normalize, bool color) {
        return NoiseMode{dimensions, type, normalize, color}.encode();
    }, nb::arg("dimensions"), nb::arg("type"), nb::arg("normalize"), nb::arg("color"));
    m.def("voronoi_mode", [](int dimensions, procedural::VoronoiFeature feature,
                             procedural::VoronoiMetric metric, bool normalize) {
        return VoronoiMode{dimensions, feature, metric, normalize}.encode();
    }, nb::arg("dimensions"), nb::arg("feature"), nb::arg("metric"), nb::arg("normalize"));
    m.def("wave_mode", [](procedural::WaveType type, procedural::WaveBandsDirection bands,
                          procedural::WaveRingsDirection rings, procedural::WaveProfile profile) {
        return WaveMode{type, bands, rings, profile}.encode();
    }, nb::arg("type"), nb::arg("bands_direction"), nb::arg("rings_direction"), nb::arg("profile"));
    nb::enum_<NormalSpace>(m, "NormalSpace")
        TEMPERA_VALUE(NormalSpace, TANGENT) TEMPERA_VALUE(NormalSpace, WORLD);
    nb::enum_<LobeKind>(m, "LobeKind")
        .value("diffuse", LobeKind::Diffuse).value("glossy", LobeKind::Glossy)
        .value("glass", LobeKind::Glass).value("metal", LobeKind::Metal)
        .value("plastic", LobeKind::Plastic).value("sheen", LobeKind::Sheen)
        .value("coat", LobeKind::Coat).value("translucent", LobeKind::Translucent)
        .value("transparent", LobeKind::Transparent);

    nb::class_<Instruction>(m, "Instruction")
        .def(nb::init<>())
        .def("__init__",
             [](Instruction* in, Op op, int mode, int dst, int a, int b, int c) {
                 new (in) Instruction{op, mode, dst, a, b, c};
             },
             nb::arg("op"), nb::arg("mode") = 0, nb::arg("dst") = 0, nb::arg("a") = 0,
             nb::arg("b") = 0, nb::arg("c") = 0)
        .def_rw("op", &Instruction::op)
        .def_rw("mode", &Instruction::mode)
        .def_rw("dst", &Instruction::dst)
        .def_rw("a", &Instruction::a)
        .def_rw("b", &Instruction::b)
        .def_rw("c", &Instruction::c)
        .def("__repr__", [](const Instruction& in) {
            return "Instruction(op=" + std::to_string(int(in.op)) + ", mode=" +
                   std::to_string(in.mode) + ", dst=" + std::to_string(in.dst) + ", a=" +
                   std::to_string(in.a) + ", b=" + std::to_string(in.b) + ", c=" +
                   std::to_string(in.c) + ")";
        });

    nb::class_<ShadingProgram>(m, "ShadingProgram")
        .def(nb::init<>())
        .def_rw("registers", &ShadingProgram::registers)
        .def_rw("code", &ShadingProgram::code)
        .def_rw("tables", &ShadingProgram::tables)
        .def_rw("textures", &ShadingProgram::textures);

    nb::class_<LobeDesc>(m, "LobeDesc")
        .def(nb::init<>())
        .def_rw("kind", &LobeDesc::kind)
        .def_rw("color", &LobeDesc::color)
        .def_rw("weight", &LobeDesc::weight)
        .def_rw("roughness", &LobeDesc::roughness)
        .def_rw("ior", &LobeDesc::ior)
        .def_rw("tint", &LobeDesc::tint)
        .def_rw("specular", &LobeDesc::specular)
        .def_rw("anisotropy", &LobeDesc::anisotropy)
        .def_rw("rotation", &LobeDesc::rotation)
        .def_rw("diffuse_roughness", &LobeDesc::diffuse_roughness)
        .def_rw("normal", &LobeDesc::normal)
        .def_rw("group", &LobeDesc::group)
        .def_rw("multiscatter", &LobeDesc::multiscatter);

    nb::class_<MaterialDesc>(m, "MaterialDesc")
        .def(nb::init<>())
        .def_rw("name", &MaterialDesc::name)
        .def_rw("program", &MaterialDesc::program)
        .def_rw("lobes", &MaterialDesc::lobes)
        .def_rw("emission", &MaterialDesc::emission)
        .def_rw("normal", &MaterialDesc::normal)
        .def_rw("tangent", &MaterialDesc::tangent);

    m.def("run_program",
          [](ShadingProgram program, std::array<float, 3> p, std::array<float, 3> normal,
             std::array<float, 3> wo, std::array<float, 2> uv, bool backfacing, int depth,
             float step, std::array<float, 6> texture_coords) {
              program.validate("run_program");
              program.fold();
              ShadingPoint sp;
              sp.p = vec(p);
              sp.ns = sp.ng = normalize(vec(normal));
              sp.wo = normalize(vec(wo));
              sp.u = uv[0];
              sp.v = uv[1];
              sp.backfacing = backfacing;
              sp.depth = depth;
              Frame f(sp.ns);
              sp.uv_tangent = f.s;
              sp.dp_dx = f.s * step;
              sp.dp_dy = f.t * step;
              // The same Object and Generated coordinates at all three corners (no bump change).
              for (auto& corner : sp.texture_coords) corner = texture_coords.data();
              std::vector<float> regs = program.registers;
              program.run(sp, regs.data());
              return nb::make_tuple(regs, program.code.size());
          },
          nb::arg("program"), nb::arg("p") = std::array<float, 3>{0, 0, 0},
          nb::arg("normal") = std::array<float, 3>{0, 0, 1},
          nb::arg("wo") = std::array<float, 3>{0, 0, 1}, nb::arg("uv") = std::array<float, 2>{0, 0},
          nb::arg("backfacing") = false, nb::arg("depth") = 0, nb::arg("step") = 1e-3f,
          nb::arg("texture_coords") = std::array<float, 6>{0, 0, 0, 0, 0, 0},
          "Folds and runs a program at a shading point with the given inputs (the bump offsets "
          "are `step` along the normal's tangent frame, with no UV change; texture_coords are the "
          "Object then Generated coordinates): (registers, "
          "instructions left after folding). A test hook.");
}

}  // namespace tempera
