"""Renders a Mitsuba 3 scene file with Mitsuba itself, for cli/tests/mitsuba.rs.

    python3 render.py SCENE.xml OUT.npy --passes P --spp S

Loads SCENE.xml in the `scalar_rgb` variant (the CPU) and renders it P
times with its own integrator (the `direct` one, for the files that
`ris render --export-scene` writes) at S samples per pixel, pass j with
seed j, so that the passes are independent. Writes OUT.npy: a float64
array of shape (P, height, width, 3), linear RGB radiance, each pass the
mean of its S box-filtered samples per pixel.
"""

import argparse

import mitsuba as mi
import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("out")
    parser.add_argument("--passes", type=int, required=True)
    parser.add_argument("--spp", type=int, required=True)
    args = parser.parse_args()
    if args.passes < 1 or args.spp < 1:
        parser.error("--passes and --spp must be at least 1")
    mi.set_variant("scalar_rgb")
    scene = mi.load_file(args.scene, spp=str(args.spp))
    passes = [
        np.array(mi.render(scene, seed=j, spp=args.spp), dtype=np.float64)
        for j in range(args.passes)
    ]
    image = np.stack(passes)
    if image.ndim != 4 or image.shape[-1] != 3:
        raise SystemExit(f"Mitsuba returned an image of shape {image.shape}, not (height, width, 3)")
    np.save(args.out, image)


if __name__ == "__main__":
    main()
