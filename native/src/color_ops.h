// Colour operations of the shading program, with Cycles' definitions (kernel/svm/color_util.h
// and mix.h): the Mix node's blend modes, HSV/HSL conversions, Hue/Saturation/Value and
// Bright/Contrast.
#pragma once
#include "math.h"
#include "shading_program.h"

namespace tempera {

inline Vec3 lerp(const Vec3& a, const Vec3& b, float t) { return a * (1.f - t) + b * t; }

inline Vec3 rgb_to_hsv(const Vec3& rgb) {
    float cmax = max_component(rgb), cmin = std::min(rgb.x, std::min(rgb.y, rgb.z));
    float delta = cmax - cmin, h = 0.f, s = cmax != 0.f ? delta / cmax : 0.f;
    if (s != 0.f) {
        Vec3 c = (Vec3(cmax) - rgb) / delta;
        if (rgb.x == cmax) h = c.z - c.y;
        else if (rgb.y == cmax) h = 2.f + c.x - c.z;
        else h = 4.f + c.y - c.x;
        h /= 6.f;
        if (h < 0.f) h += 1.f;
    }
    return {h, s, cmax};
}

inline Vec3 hsv_to_rgb(const Vec3& hsv) {
    float h = hsv.x, s = hsv.y, v = hsv.z;
    if (s == 0.f) return Vec3(v);
    if (h == 1.f) h = 0.f;
    h *= 6.f;
    float i = std::floor(h), f = h - i;
    float p = v * (1.f - s), q = v * (1.f - s * f), t = v * (1.f - s * (1.f - f));
    switch (int(i)) {
        case 0: return {v, t, p};
        case 1: return {q, v, p};
        case 2: return {p, v, t};
        case 3: return {p, q, v};
        case 4: return {t, p, v};
        default: return {v, p, q};
    }
}

inline Vec3 rgb_to_hsl(const Vec3& rgb) {
    float cmax = max_component(rgb), cmin = std::min(rgb.x, std::min(rgb.y, rgb.z));
    float l = std::min(1.f, (cmax + cmin) / 2.f), h = 0.f, s = 0.f;
    if (cmax != cmin) {
        float d = cmax - cmin;
        s = l > 0.5f ? d / (2.f - cmax - cmin) : d / (cmax + cmin);
        if (cmax == rgb.x) h = (rgb.y - rgb.z) / d + (rgb.y < rgb.z ? 6.f : 0.f);
        else if (cmax == rgb.y) h = (rgb.z - rgb.x) / d + 2.f;
        else h = (rgb.x - rgb.y) / d + 4.f;
        h /= 6.f;
    }
    return {h, s, l};
}

inline Vec3 hsl_to_rgb(const Vec3& hsl) {
    float h = hsl.x, s = hsl.y, l = hsl.z;
    // Blender's hsl_to_rgb: three hue-shifted ramps of the chroma.
    float nr = std::min(std::max(std::fabs(h * 6.f - 3.f) - 1.f, 0.f), 1.f);
    float ng = std::min(std::max(2.f - std::fabs(h * 6.f - 2.f), 0.f), 1.f);
    float nb = std::min(std::max(2.f - std::fabs(h * 6.f - 4.f), 0.f), 1.f);
    float chroma = (1.f - std::fabs(2.f * l - 1.f)) * s;
    return {(nr - 0.5f) * chroma + l, (ng - 0.5f) * chroma + l, (nb - 0.5f) * chroma + l};
}

inline Vec3 color_convert(ColorConvert mode, const Vec3& c) {
    switch (mode) {
        case ColorConvert::RGB_TO_HSV: return rgb_to_hsv(c);
        case ColorConvert::HSV_TO_RGB: return hsv_to_rgb(c);
        case ColorConvert::RGB_TO_HSL: return rgb_to_hsl(c);
        case ColorConvert::HSL_TO_RGB: return hsl_to_rgb(c);
        default: return c;
    }
}

// The Hue/Saturation/Value node: hsv = (hue, saturation, value) inputs.
inline Vec3 hue_sat_val(const Vec3& hsv_in, float fac, const Vec3& color) {
    Vec3 hsv = rgb_to_hsv(color);
    float hue = hsv.x + hsv_in.x + 0.5f;
    hsv.x = hue - std::floor(hue);
    hsv.y = clamp01(hsv.y * hsv_in.y);
    hsv.z *= hsv_in.z;
    Vec3 out = lerp(color, hsv_to_rgb(hsv), fac);
    return {std::max(out.x, 0.f), std::max(out.y, 0.f), std::max(out.z, 0.f)};
}

inline Vec3 bright_contrast(const Vec3& color, float bright, float contrast) {
    float a = 1.f + contrast, b = bright - contrast * 0.5f;
    Vec3 out = color * a + Vec3(b);
    return {std::max(out.x, 0.f), std::max(out.y, 0.f), std::max(out.z, 0.f)};
}

// One channel of the Dodge, Burn and Overlay modes.
inline float dodge(float c1, float c2, float t) {
    if (c1 == 0.f) return c1;
    float tmp = 1.f - t * c2;
    if (tmp <= 0.f) return 1.f;
    return std::min(c1 / tmp, 1.f);
}
inline float burn(float c1, float c2, float t) {
    float tmp = (1.f - t) + t * c2;
    if (tmp <= 0.f) return 0.f;
    return std::min(std::max(1.f - (1.f - c1) / tmp, 0.f), 1.f);
}
inline float overlay(float c1, float c2, float t) {
    float tm = 1.f - t;
    return c1 < 0.5f ? c1 * (tm + 2.f * t * c2) : 1.f - (tm + 2.f * t * (1.f - c2)) * (1.f - c1);
}

inline Vec3 blend(BlendMode mode, float t, const Vec3& c1, const Vec3& c2) {
    float tm = 1.f - t;
    switch (mode) {
        case BlendMode::MIX: return lerp(c1, c2, t);
        case BlendMode::DARKEN:
            return lerp(c1, {std::min(c1.x, c2.x), std::min(c1.y, c2.y), std::min(c1.z, c2.z)}, t);
        case BlendMode::LIGHTEN:
            return lerp(c1, {std::max(c1.x, c2.x), std::max(c1.y, c2.y), std::max(c1.z, c2.z)}, t);
        case BlendMode::MULTIPLY: return c1 * (Vec3(tm) + c2 * t);
        case BlendMode::SCREEN: return Vec3(1.f) - (Vec3(tm) + (Vec3(1.f) - c2) * t) * (Vec3(1.f) - c1);
        case BlendMode::ADD: return c1 + c2 * t;
        case BlendMode::SUBTRACT: return c1 - c2 * t;
        case BlendMode::DIVIDE: {
            Vec3 out = c1;
            for (int k = 0; k < 3; ++k)
                if (c2[k] != 0.f) out[k] = tm * c1[k] + t * c1[k] / c2[k];
            return out;
        }
        case BlendMode::DIFFERENCE:
            return lerp(c1, {std::fabs(c1.x - c2.x), std::fabs(c1.y - c2.y), std::fabs(c1.z - c2.z)}, t);
        case BlendMode::EXCLUSION: {
            Vec3 out = lerp(c1, c1 + c2 - c1 * c2 * 2.f, t);
            return {std::max(out.x, 0.f), std::max(out.y, 0.f), std::max(out.z, 0.f)};
        }
        case BlendMode::DODGE: return {dodge(c1.x, c2.x, t), dodge(c1.y, c2.y, t), dodge(c1.z, c2.z, t)};
        case BlendMode::BURN: return {burn(c1.x, c2.x, t), burn(c1.y, c2.y, t), burn(c1.z, c2.z, t)};
        case BlendMode::OVERLAY:
            return {overlay(c1.x, c2.x, t), overlay(c1.y, c2.y, t), overlay(c1.z, c2.z, t)};
        case BlendMode::SOFT_LIGHT: {
            Vec3 screen = Vec3(1.f) - (Vec3(1.f) - c2) * (Vec3(1.f) - c1);
            return c1 * tm + ((Vec3(1.f) - c1) * c2 * c1 + c1 * screen) * t;
        }
        case BlendMode::LINEAR_LIGHT: return c1 + (c2 * 2.f - Vec3(1.f)) * t;
        case BlendMode::HUE: {
            Vec3 hsv2 = rgb_to_hsv(c2);
            if (hsv2.y == 0.f) return c1;
            Vec3 hsv = rgb_to_hsv(c1);
            hsv.x = hsv2.x;
            return lerp(c1, hsv_to_rgb(hsv), t);
        }
        case BlendMode::SATURATION: {
            Vec3 hsv = rgb_to_hsv(c1);
            if (hsv.y == 0.f) return c1;
            hsv.y = tm * hsv.y + t * rgb_to_hsv(c2).y;
            return hsv_to_rgb(hsv);
        }
        case BlendMode::COLOR: {
            Vec3 hsv2 = rgb_to_hsv(c2);
            if (hsv2.y == 0.f) return c1;
            Vec3 hsv = rgb_to_hsv(c1);
            hsv.x = hsv2.x;
            hsv.y = hsv2.y;
            return lerp(c1, hsv_to_rgb(hsv), t);
        }
        case BlendMode::VALUE: {
            Vec3 hsv = rgb_to_hsv(c1);
            hsv.z = tm * hsv.z + t * rgb_to_hsv(c2).z;
            return hsv_to_rgb(hsv);
        }
        case BlendMode::Count: break;
    }
    return c1;
}

}  // namespace tempera
