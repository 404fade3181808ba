"""Cycles' spot lamp with a radius, as a Mitsuba 3 emitter: a sphere of radiance L whose
emission toward direction w is masked by Cycles' spot cone (tempera.lights: smoothstep of
(dot(w, axis) - cos_half) * k). Mitsuba's own spot is a point, which a path tracer cannot
see through smooth glass: the caustic scene would lose its caustic. The mask uses the
direction from the emitting point, as Cycles does for the point it samples on the lamp.
Registered as 'cycles_spot_sphere'; attach it to a sphere shape.
"""
from __future__ import annotations

import drjit as dr
import mitsuba as mi


class CyclesSpotSphere(mi.Emitter):
    def __init__(self, props):
        mi.Emitter.__init__(self, props)
        self.radiance = mi.Color3f(props.get("r"), props.get("g"), props.get("b"))
        self.axis = mi.Vector3f(props.get("ax"), props.get("ay"), props.get("az"))
        self.cos_half = mi.Float(props.get("cos_half"))
        self.smooth = mi.Float(props.get("smooth"))
        self.center = mi.Point3f(props.get("cx"), props.get("cy"), props.get("cz"))
        self.radius = mi.Float(props.get("radius"))
        self.m_flags = mi.EmitterFlags.Surface

    def mask(self, w):
        """w: unit direction light travels; Cycles' smoothstep cone."""
        t = dr.clip((dr.dot(w, self.axis) - self.cos_half) * self.smooth, 0.0, 1.0)
        return t * t * (3.0 - 2.0 * t)

    def eval(self, si, active=True):
        front = mi.Frame3f.cos_theta(si.wi) > 0
        w = si.to_world(si.wi)
        return dr.select(active & front, self.radiance * self.mask(w), 0.0)

    def cone(self, p):
        """The sphere as seen from p: unit axis to its centre, distance, cos of the half-angle."""
        dc = self.center - p
        dist = dr.norm(dc)
        sin2 = dr.minimum(self.radius * self.radius / dr.maximum(dist * dist, 1e-20), 1.0)
        return dc / dist, dist, dr.safe_sqrt(1.0 - sin2)

    def sample_direction(self, it, sample, active=True):
        # Uniform in the cone the sphere subtends (Mitsuba's sphere does the same).
        axis, dist, cos_max = self.cone(it.p)
        cos_t = (1.0 - sample.x) + sample.x * cos_max
        sin_t = dr.safe_sqrt(1.0 - cos_t * cos_t)
        s, c = dr.sincos(2.0 * dr.pi * sample.y)
        d = mi.Frame3f(axis).to_world(mi.Vector3f(c * sin_t, s * sin_t, cos_t))
        t = dist * cos_t - dr.safe_sqrt(self.radius * self.radius - dist * dist * sin_t * sin_t)
        ds = dr.zeros(mi.DirectionSample3f)
        ds.p = it.p + d * t
        ds.n = (ds.p - self.center) / self.radius
        ds.d, ds.dist = d, t
        ds.pdf = 1.0 / (2.0 * dr.pi * dr.maximum(1.0 - cos_max, 1e-12))
        ds.delta = False
        ds.emitter = mi.EmitterPtr(self)
        ok = active & (dist > self.radius)
        return ds, dr.select(ok, self.radiance * self.mask(-d) / ds.pdf, 0.0)

    def pdf_direction(self, it, ds, active=True):
        _, dist, cos_max = self.cone(it.p)
        ok = active & (dist > self.radius)
        return dr.select(ok, 1.0 / (2.0 * dr.pi * dr.maximum(1.0 - cos_max, 1e-12)), 0.0)

    def eval_direction(self, it, ds, active=True):
        return dr.select(active, self.radiance * self.mask(-ds.d), 0.0)

    def traverse(self, callback):
        pass

    def to_string(self):
        return "CyclesSpotSphere[]"


def register() -> None:
    mi.register_emitter("cycles_spot_sphere", lambda props: CyclesSpotSphere(props))
