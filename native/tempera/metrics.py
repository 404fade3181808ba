"""Image error metrics: against a reference, and tests whose thresholds come from noise.

Two families live here.

Parity tests (`compare`, `excess_error_z`). Each estimate carries the variance of every
pixel's mean (Tempera's EXR 'variance.*' channels, the references' 'var.*' channels). If
two independent estimates are unbiased, E[(a - r)^2] = var_a + var_r pixel by pixel, so
the excess squared error summed over all pixels is zero-mean, and dividing it by its own
estimated standard error gives a statistic that is close to a standard normal when the
renders agree and grows with any systematic difference.

Benchmark metrics (`relative_mse`, `bright_spot_count`, `mean_bias`, `mean_hdr_flip`, and
`image_errors`, which computes all four). They measure how far a render is from a
reference, the quantities that equal-time comparisons of integrators report.

Conventions: images are (H, W, C) arrays of linear scene-referred RGB (extra channels,
such as alpha, are ignored where a function says so). Variances are per pixel and per
channel: the variance of that pixel's estimate, not of one sample. Luminance is
Y = 0.2126 R + 0.7152 G + 0.0722 B, the Rec. 709 weights of Blender's linear sRGB.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LUMINANCE_WEIGHTS = np.array([0.2126, 0.7152, 0.0722])

# bright_spot_count defaults; see its docstring.
BRIGHT_SPOT_THRESHOLD = 1.0
BRIGHT_SPOT_FLOOR = 0.1


@dataclass
class Comparison:
    mean_ratio: np.ndarray      # per channel: mean(a) / mean(r)
    relative_mse: float         # mean((a - r)^2) / mean(r^2 ... ) see relative_mse()
    excess_error_z: float       # the normalised excess squared error described above
    mse_over_expected: float    # sum (a - r)^2 / sum (var_a + var_r); 1 when unbiased


def neighbour_products(v, correlation) -> np.ndarray:
    """Pixel by pixel, sum over the kernel's offsets l != 0 of c(l) v[i] v[i + l]
    (c: `correlation`, offset 0 in its middle; pixels beyond the edge count 0). v: (H, W, C)."""
    v = np.asarray(v, np.float64)
    h, w = v.shape[:2]
    reach = correlation.shape[0] // 2
    out = np.zeros_like(v)
    for dy in range(-reach, reach + 1):
        for dx in range(-reach, reach + 1):
            c = correlation[dy + reach, dx + reach]
            if (dx, dy) == (0, 0) or c == 0:
                continue
            ys, yd = slice(max(dy, 0), h + min(dy, 0)), slice(max(-dy, 0), h + min(-dy, 0))
            xs, xd = slice(max(dx, 0), w + min(dx, 0)), slice(max(-dx, 0), w + min(-dx, 0))
            out[yd, xd] += c * v[yd, xd] * v[ys, xs]
    return out


def sum_variance(variance, correlation=None) -> np.ndarray:
    """Per channel, the variance of the sum over pixels of an estimate whose pixels have
    these variances and correlate by offset as `correlation` says (None: independently):
    sum_i v_i + sum_i sum_(l != 0) rho(l) sqrt(v_i v_(i+l))."""
    v = np.asarray(variance, np.float64)
    total = v.sum(axis=(0, 1))
    if correlation is not None and correlation.size > 1:
        sd = np.sqrt(np.maximum(v, 0.0))
        total = total + neighbour_products(sd, correlation).sum(axis=(0, 1))
    return total


def excess_error_z(a, var_a, r, var_r, correlation=None) -> tuple[float, float]:
    """correlation: how render a's pixel errors correlate by offset (a splatting film's,
    Snapshot.correlation); the reference's pixels are independent."""
    d2 = (np.asarray(a, np.float64) - r) ** 2
    expected = np.asarray(var_a, np.float64) + var_r
    t = (d2 - expected).ravel()
    # Var(sum t): the diagonal from the data; when a's pixels correlate, the covariances
    # of squared Gaussian errors too, Cov(e_i^2, e_j^2) = 2 rho_ij^2 va_i va_j.
    variance = np.sum(t * t)
    if correlation is not None and correlation.size > 1:
        variance += 2.0 * neighbour_products(var_a, correlation ** 2).sum()
    scale = np.sqrt(variance)
    z = float(t.sum() / scale) if scale > 0 else 0.0
    ratio = float(d2.sum() / expected.sum()) if expected.sum() > 0 else float("inf") * (d2.sum() > 0)
    return z, ratio


def relative_mse(a, r, eps: float = 1e-2, reference_variance=None) -> float:
    """mean((a - r)^2 / (r^2 + eps)): the usual rendering metric, eps keeps black pixels sane.

    The mean runs over every pixel and every channel given: pass RGB only. eps is
    absolute (in the images' units): pixels much darker than sqrt(eps) = 0.1 are
    weighted as if their reference value were 0.1.

    A noisy reference inflates the error: E[(a - r)^2] = (a - truth)^2 + var_r. Given
    reference_variance (per pixel and channel, the variance of the reference's mean),
    that expected excess is subtracted pixel by pixel,
    mean(((a - r)^2 - var_r) / (r^2 + eps)), which estimates the error against the
    noise-free image. What remains is second order in the reference's relative noise
    per pixel (from the noisy r in the denominator; for a render with a systematic
    relative error d it is about 4 (sd_r / r)^2 / d of the result). It can come out
    negative when the render is closer to the truth than the reference's noise can
    resolve.
    """
    a = np.asarray(a, np.float64)
    r = np.asarray(r, np.float64)
    squared_error = (a - r) ** 2
    if reference_variance is not None:
        squared_error = squared_error - np.asarray(reference_variance, np.float64)
    return float(np.mean(squared_error / (r * r + eps)))


def luminance(image) -> np.ndarray:
    """(H, W) luminance of the first three channels of an (H, W, C) image."""
    return np.asarray(image, np.float64)[..., :3] @ LUMINANCE_WEIGHTS


def bright_spot_mask(a, r, threshold: float = BRIGHT_SPOT_THRESHOLD,
                     floor: float = BRIGHT_SPOT_FLOOR) -> np.ndarray:
    """The pixels that bright_spot_count counts, as an (H, W) boolean mask."""
    if threshold <= 0 or floor <= 0:
        raise ValueError("threshold and floor must be positive")
    y_a, y_r = luminance(a), luminance(r)
    c = floor * y_r.mean()
    return np.abs(y_a - y_r) > threshold * (y_r + c)


def bright_spot_count(a, r, threshold: float = BRIGHT_SPOT_THRESHOLD,
                      floor: float = BRIGHT_SPOT_FLOOR) -> int:
    """The number of pixels whose error is large relative to the reference.

    Definition. With Y_a and Y_r the luminances of render and reference at a pixel,
    and Ybar_r the mean luminance of the whole reference image, a pixel is a bright
    spot when

        |Y_a - Y_r| > t * (Y_r + c),   c = f * Ybar_r,

    with t = `threshold` (default 1) and f = `floor` (default 0.1). The floor c ties
    the test to the image's own brightness, so it does not depend on units or
    exposure, and a pixel that is black in the reference counts only when the render
    puts more than t * f of the image mean there (faint noise in a black region is
    not a bright spot, a firefly is).

    With the default t = 1 a pixel counts when it is brighter than 2 Y_r + c: at
    least twice what it should be. For t >= 1 only pixels that are too bright can
    count, because Y_a >= 0 makes Y_r - Y_a <= Y_r < t (Y_r + c): the metric counts
    the fireflies and splotches of path tracing and Metropolis sampling, and not the
    dark holes next to them. Smaller t also counts pixels that are too dark.

    The reference's own noise adds to the error: keep t well above the reference's
    relative noise per pixel (a few percent for the measurement scenes).
    """
    return int(bright_spot_mask(a, r, threshold, floor).sum())


@dataclass
class MeanBias:
    """The error of the image's mean luminance, and the noise in that error."""
    bias: float        # mean(Y_a) - mean(Y_r), absolute
    relative: float    # bias / mean(Y_r)
    stderr: float      # standard error of bias, from the variances given; 0 without any
    z: float           # bias / stderr (nan when stderr is 0)


def mean_luminance_stderr(variance) -> float:
    """Standard error of an image's mean luminance, from per-pixel, per-channel variances.

    Pixels are taken as independent (true when every sample lands in one pixel, as
    with Cycles' and Tempera's importance-sampled pixel filter and independent paths;
    not for Metropolis renders, whose pixels are correlated: use the spread between
    seeds there). The channels of one pixel come from the same paths and are strongly
    correlated, so a pixel's standard deviation is bounded by the sum
    sum_c w_c sqrt(var_c), which is exact for perfectly correlated channels and an
    upper bound otherwise. The result is sqrt(sum over pixels of that squared) / N.
    """
    sd = np.sqrt(np.maximum(np.asarray(variance, np.float64)[..., :3], 0.0)) @ LUMINANCE_WEIGHTS
    return float(np.sqrt(np.sum(sd * sd)) / sd.size)


def mean_bias(a, r, var_a=None, var_r=None) -> MeanBias:
    """The bias of the render's image mean against the reference's, with its standard error.

    bias = mean(Y_a) - mean(Y_r) over all pixels (luminance, see the module docstring).
    Its standard error combines, as independent estimates, the standard errors of
    both means from whichever of var_a and var_r is given
    (see mean_luminance_stderr). z = bias / stderr: |z| well above 3 means the
    render's mean differs from the reference's by more than their noise explains.
    """
    y_a, y_r = luminance(a).mean(), luminance(r).mean()
    bias = float(y_a - y_r)
    variance = sum(mean_luminance_stderr(v) ** 2 for v in (var_a, var_r) if v is not None)
    stderr = float(np.sqrt(variance))
    relative = bias / y_r if y_r > 0 else float("nan")
    z = bias / stderr if stderr > 0 else float("nan")
    return MeanBias(bias, float(relative), stderr, float(z))


def _flip_evaluator():
    try:
        import flip_evaluator
    except ImportError as e:
        raise ImportError("mean_hdr_flip needs NVIDIA's FLIP: pip install flip-evaluator "
                          "(it is in requirements.txt)") from e
    return flip_evaluator


def hdr_flip(a, r, pixels_per_degree: float | None = None,
             start_exposure: float | None = None, stop_exposure: float | None = None,
             num_exposures: int | None = None):
    """HDR-FLIP (Andersson et al. 2021, NVIDIA's flip-evaluator) of render a against r.

    Returns (mean FLIP, (H, W) error map); FLIP is in [0, 1], 0 for identical images.
    HDR-FLIP tone-maps both images (ACES) at a range of exposures and keeps, per
    pixel, the largest LDR-FLIP error. The exposure range is computed from the
    reference alone unless given (both ends, or neither), so every render compared
    with one reference is judged at the same exposures. FLIP takes the range's
    stop from the reference's median luminance: on a mostly dark image (the
    `caustic` scene) it reaches 9 stops of brightening, and the noise of the dark
    regions dominates the mean, so compare such scenes with a fixed range as well.
    pixels_per_degree is the viewing condition; None keeps FLIP's default, about
    67 (a 0.7 m wide 4K monitor seen from 0.7 m).
    """
    flip = _flip_evaluator()
    if pixels_per_degree is not None and not pixels_per_degree > 0:
        raise ValueError("pixels_per_degree must be positive")
    images = []
    for name, image in (("reference", r), ("render", a)):
        image = np.asarray(image, np.float32)[..., :3]
        if image.ndim != 3 or image.shape[2] != 3:
            raise ValueError(f"the {name} must be an (H, W, 3+) image, not {image.shape}")
        if not np.isfinite(image).all():
            raise ValueError(f"the {name} has non-finite pixels")
        # FLIP takes non-negative radiance.
        images.append(np.ascontiguousarray(np.maximum(image, 0.0)))
    if images[0].shape != images[1].shape:
        raise ValueError(f"shapes differ: {images[1].shape} against {images[0].shape}")
    # flip-evaluator exits the interpreter, instead of raising, when its exposure range
    # is invalid: a black reference, or start above stop. Check those here.
    if not luminance(images[0]).max() > 0:
        raise ValueError("the reference is black: HDR-FLIP's exposure range is undefined")
    if (start_exposure is None) != (stop_exposure is None):
        raise ValueError("give both start_exposure and stop_exposure, or neither")
    if start_exposure is not None and not start_exposure <= stop_exposure:
        raise ValueError("start_exposure must not exceed stop_exposure")
    if num_exposures is not None and num_exposures < 2:
        raise ValueError("num_exposures must be at least 2")
    parameters = {}
    if pixels_per_degree is not None:
        parameters["ppd"] = float(pixels_per_degree)
    if start_exposure is not None:
        parameters["startExposure"] = float(start_exposure)
        parameters["stopExposure"] = float(stop_exposure)
    if num_exposures is not None:
        parameters["numExposures"] = int(num_exposures)
    error_map, mean, _ = flip.evaluate(images[0], images[1], "HDR", applyMagma=False,
                                       computeMeanError=True, parameters=parameters)
    return float(mean), np.asarray(error_map)[..., 0]


def mean_hdr_flip(a, r, **kwargs) -> float:
    """The mean HDR-FLIP error of render a against reference r (see hdr_flip)."""
    return hdr_flip(a, r, **kwargs)[0]


@dataclass
class ImageErrors:
    """The benchmark metrics of one render against a reference."""
    relative_mse: float       # relative_mse on RGB, reference noise subtracted when known
    bright_spots: int         # bright_spot_count with the default threshold and floor
    mean_bias: MeanBias       # bias of the mean luminance, with its standard error
    mean_flip: float | None   # mean HDR-FLIP; None when not asked for


def image_errors(a, r, var_a=None, var_r=None, flip: bool = True) -> ImageErrors:
    """All four benchmark metrics of render a against reference r, with the defaults."""
    a = np.asarray(a, np.float64)[..., :3]
    r = np.asarray(r, np.float64)[..., :3]
    if a.shape != r.shape:
        raise ValueError(f"shapes differ: {a.shape} against {r.shape}")
    ref_var = None if var_r is None else np.asarray(var_r, np.float64)[..., :3]
    return ImageErrors(
        relative_mse=relative_mse(a, r, reference_variance=ref_var),
        bright_spots=bright_spot_count(a, r),
        mean_bias=mean_bias(a, r, var_a, var_r),
        mean_flip=mean_hdr_flip(a, r) if flip else None,
    )


def compare(a, var_a, r, var_r, correlation=None) -> Comparison:
    a, r = np.asarray(a, np.float64)[..., :3], np.asarray(r, np.float64)[..., :3]
    ref_mean = r.mean(axis=(0, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(ref_mean > 0, a.mean(axis=(0, 1)) / ref_mean, np.nan)
    z, over = excess_error_z(a, var_a[..., :3], r, var_r[..., :3], correlation)
    return Comparison(ratio, relative_mse(a, r), z, over)
