#include "scene.h"

#include <stdexcept>
#include <string>

#include "albedo_tables.h"

namespace tempera {

namespace {

Lamp unpack_lamp(const float* r) {
    Lamp lamp;
    int type = int(r[0]);
    if (type < 0 || type > int(LampType::AreaEllipse)) throw std::invalid_argument("unknown lamp type");
    lamp.type = LampType(type);
    lamp.position = load3(r + 1);
    lamp.axis = normalize(load3(r + 4));
    lamp.u = load3(r + 7);
    lamp.v = load3(r + 10);
    lamp.emitted = load3(r + 13);
    lamp.radius = r[16];
    lamp.spot_cos_half = r[17];
    lamp.spot_smooth = r[18];
    lamp.flags = int(r[19]);
    if (lamp.type == LampType::Sphere && lamp.spot_cos_half >= -1.f) {
        lamp.u = normalize(lamp.u);
        lamp.v = normalize(lamp.v);
        lamp.spot_scale_u = r[20];
        lamp.spot_scale_v = r[21];
    }
    if (lamp.type == LampType::AreaRect || lamp.type == LampType::AreaEllipse) {
        lamp.tan_half_spread = r[20];
        lamp.spread_norm = r[21];
    }
    if (lamp.type == LampType::AreaRect) lamp.area = 4.f * length(cross(lamp.u, lamp.v));
    if (lamp.type == LampType::AreaEllipse) lamp.area = kPi * length(cross(lamp.u, lamp.v));
    if (lamp.type == LampType::Sun) lamp.sun_cos_max = std::cos(lamp.radius);
    return lamp;
}

}  // namespace

void Scene::build_triangle_records() {
    triangle_records.resize(size_t(num_triangles));
    for (int t = 0; t < num_triangles; ++t) {
        TriangleRecord& r = triangle_records[size_t(t)];
        const int32_t* idx = triangles + 3 * size_t(t);
        r.v0 = load3(positions + 3 * size_t(idx[0]));
        r.v1 = load3(positions + 3 * size_t(idx[1]));
        r.v2 = load3(positions + 3 * size_t(idx[2]));
        Vec3 ng = cross(r.v1 - r.v0, r.v2 - r.v0);
        float len = length(ng);
        r.ng = len > 0.f ? ng / len : Vec3(0.f, 0.f, 1.f);
        r.material = material_ids[t];
        r.emitter = -1;
        const float* n = normals + 9 * size_t(t);
        bool same = true;
        for (int k = 0; k < 3; ++k) same &= n[k] == n[3 + k] && n[k] == n[6 + k];
        // Used as is only when it is a unit vector, as the interpolation would make it.
        float n_len = length(load3(n));
        r.flat = same && std::fabs(n_len - 1.f) <= 1e-6f ? 1 : 0;
    }
}

void Scene::build(std::vector<MaterialDesc> material_descs, const float* light_records,
                  int num_lamps, const float* light_powers) {
    lobes.clear();
    materials.clear();
    bool needs_reflection_tables = false, needs_glass_tables = false;
    for (MaterialDesc& desc : material_descs) {
        for (const LobeDesc& d : desc.lobes) {
            needs_reflection_tables |= d.kind == LobeKind::Plastic || d.kind == LobeKind::Coat ||
                                       (d.multiscatter && d.kind != LobeKind::Glass);
            needs_glass_tables |= d.multiscatter && d.kind == LobeKind::Glass;
        }
        materials.push_back(build_material(std::move(desc), lobes));
    }
    albedo::prepare(needs_reflection_tables, needs_glass_tables);
    lamps.clear();
    std::vector<double> power;
    for (int i = 0; i < num_lamps; ++i) {
        lamps.push_back(unpack_lamp(light_records + i * kLightRecord));
        power.push_back(std::max(double(light_powers[i]), 0.0));
    }
    build_triangle_records();
    // Emissive triangles join the light distribution, weighted by their two-sided power.
    emitter_triangles.clear();
    emitter_area.clear();
    for (int t = 0; t < num_triangles; ++t) {
        TriangleRecord& r = triangle_records[size_t(t)];
        float lum = luminance(emission_estimate(*this, materials[r.material], t));
        if (!(lum > 0.f)) continue;
        float area = 0.5f * length(cross(r.v1 - r.v0, r.v2 - r.v0));
        if (!(area > 0.f)) continue;
        r.emitter = int32_t(emitter_triangles.size());
        emitter_triangles.push_back(t);
        emitter_area.push_back(area);
        power.push_back(double(lum) * area * 2.0 * kPi);
    }
    // The environment map's power, for selection only: its radiance integrated over the
    // sphere, through the disk that the scene's bounding sphere shows it.
    environment_is_light = environment.sampled() && environment.visible(kWorldVisibleBounce);
    if (environment_is_light) {
        double radius = std::max(double(scene_radius), 1e-3);
        power.push_back(double(kPi) * radius * radius * environment.luminance_integral());
    }
    double total = 0;
    for (double p : power) total += p;
    light_cdf.assign(power.size(), 1.0);
    light_pmf.assign(power.size(), 0.f);
    double running = 0;
    for (size_t i = 0; i < power.size(); ++i) {
        // With zero total power every light is equally likely; lights stay finite.
        double p = total > 0 ? power[i] / total : 1.0 / double(power.size());
        light_pmf[i] = float(p);
        running += p;
        light_cdf[i] = running;
    }
    if (!light_cdf.empty()) light_cdf.back() = 1.0;
}

}  // namespace tempera
