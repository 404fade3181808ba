// Directional albedos of single-scattering GGX, for multiple-scattering energy compensation
// and for layering (how much light a specular layer leaves to the layers below it).
//
// The tables are computed here, once, the first time a scene needs them (measured on a busy
// machine: 0.2 s for the reflection tables, about 1 s more for the glass tables, which only
// Multiscatter GGX glass needs), by deterministic stratified quadrature over visible normals.
// They lie on Cycles' grids and mean what Cycles' precomputed tables mean (ggx_E agrees with
// Cycles' to 4e-5 on average, 4e-4 at most), so a lookup gives what Cycles' lookup gives:
//   rough = sqrt(alpha) from 0 to 1 (Cycles uses sqrt(sqrt(alpha_x alpha_y)) when anisotropic),
//   mu    = the cosine of the outgoing direction, 0 to 1,
//   z     = sqrt((eta - 1) / (eta + 1)) for eta >= 1 (the inverse tables take 1 / eta).
#pragma once

namespace tempera::albedo {

// GGX reflection with F = 1.
float ggx_E(float rough, float mu);
float ggx_E_average(float rough);  // 2 int E(mu) mu dmu
// A rough dielectric (reflection plus transmission, real Fresnel); eta = n_t / n_i. For
// eta < 1 these follow the physics, which Cycles' precomputed tables do not quite do at
// grazing angles and high roughness (up to 0.1 apart there; an independent Monte Carlo
// estimate agrees with ours).
float glass_E(float rough, float mu, float eta);
float glass_E_average(float rough, float eta);
// The average, over the visible normals of a reflection, of the dielectric Fresnel remapped
// to run from 0 at F0 to 1 at grazing (see dielectric_remap): the estimated albedo of a
// Fresnel-weighted GGX layer is mix(f0, 1, s). eta >= 1.
float dielectric_s(float rough, float mu, float eta);

// Computes the tables a scene will use now, so that no render thread waits for them.
void prepare(bool reflection, bool glass);

}  // namespace tempera::albedo
