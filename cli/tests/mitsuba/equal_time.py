"""Mitsuba's `direct` integrator as a peer row of `ris render --method all`.

    python3 equal_time.py SCENE.xml REFERENCE.png --seconds S [--seeds N]
        [--calibration-spp C] [--is-mse M]

SCENE.xml is a scene that `ris render --export-scene` wrote (with the
flags of the run it is compared with: the same --size and, with
--motion, the frame the run's image shows); REFERENCE.png is the 16-bit
reference that run wrote or read (`--reference`), whose `ris-scale` text
chunk gives its linear scale. S is the seconds per frame the row is to
match, e.g. light sampling's from the run's table.

Mitsuba renders the file in the `scalar_rgb` variant (the CPU), timed
around `mi.render` alone (the scene loaded once, before): at C and 4C
spp (C = 4 by default) to fit its seconds as a + b spp, then at the spp
that takes S seconds by that fit, with seeds 0 .. N-1 (N = 4 by
default, at least 2). Each render's MSE against the reference is over
pixels and RGB channels, as `ris render` computes it.

Mitsuba's box filter averages each pixel's square, and the demo's
reference takes each pixel's centre, so Mitsuba's MSE against it cannot
fall below the squared difference of the two (at the edges of shapes and
shadows, and of the lights the camera sees, where the demo's methods have
no error). So the script also prints Mitsuba's variance at that budget,
the per-pixel sample variance over the N renders averaged over pixels
and channels: unbiased for the MSE Mitsuba would have against its own
converged image, the figure to set beside the demo's unbiased methods'
MSE (their expected MSE is their variance).

Run it on the machine and core the `ris` run was timed on (`taskset -c
1 ...` as the run was): Mitsuba uses every core it is given.
"""

import argparse
import struct
import time
import zlib

import mitsuba as mi
import numpy as np


def read_reference(path: str) -> np.ndarray:
    """The linear RGB image of a 16-bit PNG written by `ris render`:
    its samples over 65535 times its `ris-scale` text chunk, shape
    (height, width, 3)."""
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise SystemExit(f"{path}: not a PNG")
    pos, idat, scale, header = 8, b"", None, None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"tEXt":
            key, _, value = body.partition(b"\0")
            if key == b"ris-scale":
                scale = float(value)
    if header is None or scale is None:
        raise SystemExit(f"{path}: not a reference of ris render (no ris-scale chunk)")
    width, height, depth, colour, _, _, interlace = header
    if (depth, colour, interlace) != (16, 2, 0):
        raise SystemExit(f"{path}: not a 16-bit RGB PNG without interlacing")
    raw = zlib.decompress(idat)
    stride, bpp = width * 6, 6
    rows = np.zeros((height, stride), dtype=np.int64)
    prev = np.zeros(stride, dtype=np.int64)
    for y in range(height):
        start = y * (stride + 1)
        kind = raw[start]
        line = np.frombuffer(raw[start + 1 : start + 1 + stride], dtype=np.uint8).astype(np.int64)
        out = np.zeros(stride, dtype=np.int64)
        for x in range(stride):
            a = out[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if kind == 0:
                pred = 0
            elif kind == 1:
                pred = a
            elif kind == 2:
                pred = b
            elif kind == 3:
                pred = (a + b) // 2
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            else:
                raise SystemExit(f"{path}: unknown PNG filter {kind}")
            out[x] = (line[x] + pred) & 0xFF
        rows[y] = out
        prev = out
    words = rows.reshape(height, width * 3, 2)
    values = (words[..., 0] << 8) | words[..., 1]
    return values.reshape(height, width, 3).astype(np.float64) / 65535.0 * scale


def render(scene, spp: int, seed: int) -> tuple[np.ndarray, float]:
    """One render at `spp`, linear RGB, and its seconds."""
    start = time.perf_counter()
    image = mi.render(scene, seed=seed, spp=spp)
    image = np.array(image, dtype=np.float64)
    return image, time.perf_counter() - start


def mse(image: np.ndarray, reference: np.ndarray) -> float:
    return float(np.mean((image - reference) ** 2))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("reference")
    parser.add_argument("--seconds", type=float, required=True)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--calibration-spp", type=int, default=4)
    parser.add_argument("--is-mse", type=float, help="light sampling's MSE, for the ratio")
    args = parser.parse_args()
    if args.seconds <= 0 or args.seeds < 2 or args.calibration_spp < 1:
        parser.error("--seconds and --calibration-spp must be positive, --seeds at least 2")
    mi.set_variant("scalar_rgb")
    reference = read_reference(args.reference)
    scene = mi.load_file(args.scene)
    size = tuple(scene.sensors()[0].film().size())
    if (reference.shape[1], reference.shape[0]) != size:
        raise SystemExit(f"the reference is {reference.shape[1]}x{reference.shape[0]}, the scene's film {size[0]}x{size[1]}")
    # A first render warms Mitsuba's caches; the next two are timed.
    c = args.calibration_spp
    render(scene, 1, 10**6)
    _, low = render(scene, c, 10**6 + 1)
    _, high = render(scene, 4 * c, 10**6 + 2)
    per_spp = max((high - low) / (3 * c), 1e-12)
    fixed = max(low - per_spp * c, 0.0)
    spp = max(1, round((args.seconds - fixed) / per_spp))
    print(
        f"mitsuba direct, scalar_rgb, {size[0]}x{size[1]}: {fixed:.4g} s + {per_spp:.4g} s per spp; "
        f"{spp} spp for {args.seconds:.4g} s"
    )
    print(f"{'seed':>4} {'spp':>6} {'s/frame':>9} {'MSE':>11}" + ("   MSE/IS" if args.is_mse else ""))
    images = []
    for seed in range(args.seeds):
        image, seconds = render(scene, spp, seed)
        images.append(image)
        error = mse(image, reference)
        ratio = f" {error / args.is_mse:8.3f}" if args.is_mse else ""
        print(f"{seed:>4} {spp:>6} {seconds:>9.3f} {error:>11.4e}{ratio}")
    variance = float(np.mean(np.var(np.stack(images), axis=0, ddof=1)))
    ratio = f", {variance / args.is_mse:.3f} of light sampling's MSE" if args.is_mse else ""
    print(f"variance at {spp} spp (over the {args.seeds} seeds): {variance:.4e}{ratio}")


if __name__ == "__main__":
    main()
