#!/usr/bin/env python3
"""A notebook-style loop with the Python module: one Renderer (the volume stays on the device), a
sweep over the phase plate's wavelength, and a turn of the camera; the frames go to PNG-free numpy
arrays, summarised here. Run from the build tree:

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/wavelength_sweep.py [VOLUME]

VOLUME: any file the command line reads (MRC, TIFF, NIfTI, NRRD, ...); default a synthetic cell-like
blob made here with numpy, indexed [z, y, x] as mrcfile and tifffile give it.
"""
import sys
import time

import numpy as np

import interfero


def synthetic_cell(n=96):
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32)
    c = n / 2
    r = np.sqrt((x - c) ** 2 + (y - c) ** 2 + ((z - c) * 1.3) ** 2)
    membrane = np.exp(-((r - 0.38 * n) / 1.5) ** 2)
    nucleus = 0.6 * np.exp(-((x - 0.45 * n) ** 2 + (y - 0.55 * n) ** 2 + (z - c) ** 2) / (0.02 * n * n))
    rng = np.random.default_rng(1)
    return (membrane + nucleus + 0.02 * rng.standard_normal((n, n, n))).astype(np.float32)


def main():
    volume = sys.argv[1] if len(sys.argv) > 1 else synthetic_cell()
    r = interfero.Renderer(volume, modes=["pcvr"], size=(320, 240))
    print(f"volume {r.dims} (z, y, x); pcvr parameters: {r.params['pcvr']}")
    first = r.render()
    opd = first["pcvr"]["opd"]
    auto = first["pcvr"]["scalars"]["wavelength"]
    print(f"OPD range {opd.min():.4g} .. {opd.max():.4g} {first['pcvr']['opd_unit']}; automatic wavelength {auto:.4g}")
    for factor in (0.5, 1.0, 2.0, 4.0):
        t = time.time()
        img = r.render(params={"pcvr": {"wavelength": factor * auto}})["pcvr"]["rgba"]
        lum = img[..., :3].mean(axis=2)
        print(f"  wavelength {factor * auto:8.4g}: mean {lum.mean():.3f}, contrast (std) {lum.std():.3f}, "
              f"{1e3 * (time.time() - t):.0f} ms")
    for az in (0, 90, 180):
        img = r.render(camera={"azimuth_deg": az, "elevation_deg": 20})["pcvr"]["rgba"]
        print(f"  azimuth {az:3d}: mean {img[..., :3].mean():.3f}")


if __name__ == "__main__":
    main()
