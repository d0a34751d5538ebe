"""The Python module against the engine's own numbers: run by ctest (`python_module`), from the build
tree, with Debian's /usr/bin/python3, numpy and pytest."""
import json
import os

import numpy as np
import pytest

import interfero


def blob(nz=24, ny=20, nx=28, dtype=np.float32):
    z, y, x = np.mgrid[0:nz, 0:ny, 0:nx]
    v = np.exp(-((x - nx / 2) ** 2 + (y - ny / 2) ** 2 + (z - nz / 2) ** 2) / 30.0)
    return v.astype(dtype)


def test_render_returns_images_per_mode_with_their_channels():
    out = interfero.render(blob(), modes=["dvr", "pcvr", "dicvr"], size=(40, 30))
    assert set(out) == {"dvr", "pcvr", "dicvr"}
    for m in out.values():
        assert m["rgba"].shape == (30, 40, 4) and m["rgba"].dtype == np.float32
        assert np.isfinite(m["rgba"]).all()
    assert out["pcvr"]["opd"].shape == (30, 40) and out["pcvr"]["opd"].max() > 0
    assert out["dicvr"]["dopd"].shape == (30, 40)
    assert out["pcvr"]["params"]["wavelength"] == "auto"
    assert out["pcvr"]["scalars"]["wavelength"] > 0  # the automatic wavelength it chose


def test_numpy_axes_are_z_y_x_and_spacing_is_z_y_x():
    # A volume longer along x than y: the +z view's default size is its x-y cross-section.
    v = blob(nz=8, ny=12, nx=20)
    r = interfero.Renderer(v, modes=["pcvr"], camera="+z", spacing=(2.0, 1.0, 1.0), unit="um")
    assert r.dims == (8, 12, 20)
    out = r.render()
    assert out["pcvr"]["opd"].shape == (12, 20)
    assert out["pcvr"]["opd_unit"] == "um"


def test_dtypes_agree_with_their_float32_values():
    ref = interfero.render((blob() * 1000).astype(np.float32), modes=["pcvr"], size=(24, 18), camera="+z")
    for dt in (np.uint16, np.int16, np.int32, np.float16, np.float64):
        out = interfero.render((blob() * 1000).astype(np.float32).astype(dt), modes=["pcvr"], size=(24, 18), camera="+z")
        # (integers and float16 round the values: the OPD moves by at most that rounding over the path)
        np.testing.assert_allclose(out["pcvr"]["opd"], ref["pcvr"]["opd"], rtol=2e-3, atol=2e-3 * ref["pcvr"]["opd"].max())
    # A view that is not C-contiguous (reversed x) is copied, and is the mirror image.
    v = blob()
    flipped = interfero.render(v[:, :, ::-1], modes=["pcvr"], camera="+z")["pcvr"]["opd"]
    direct = interfero.render(v, modes=["pcvr"], camera="+z")["pcvr"]["opd"]
    np.testing.assert_allclose(flipped, direct[:, ::-1], rtol=1e-5, atol=1e-6 * direct.max())


def test_an_array_and_the_same_bytes_in_a_file_render_alike(tmp_path):
    v = blob()
    raw = tmp_path / "blob.raw"
    v.tofile(raw)
    (tmp_path / "blob.raw.json").write_text(json.dumps({"dims": [28, 20, 24], "type": "float32"}))
    a = interfero.render(v, modes=["dvr", "pcvr"], size=(32, 24))
    b = interfero.render(str(raw), modes=["dvr", "pcvr"], size=(32, 24))
    for mode in ("dvr", "pcvr"):
        np.testing.assert_array_equal(a[mode]["rgba"], b[mode]["rgba"])
    np.testing.assert_array_equal(a["pcvr"]["opd"], b["pcvr"]["opd"])


def exact_column_integral(col, dz):
    """The exact integral along z of the trilinear field through one column of voxel centres: linear
    between centres, constant (clamped) over the half voxel at each face."""
    return dz * (0.5 * col[0] + 0.5 * col[-1] + np.sum(0.5 * (col[:-1] + col[1:])))


@pytest.mark.parametrize("along_z", [False, True])
def test_opd_against_the_exact_line_integral(along_z):
    # f(D) = 0.05 D (the index map's points), an orthographic +z view with pixel centres on voxel
    # centres: the OPD of a pixel is 0.05 times the exact integral of its column, constant along z or
    # a Gaussian along it (the engine integrates a piecewise-linear index map exactly per segment).
    nz, ny, nx = 32, 6, 10
    z, y, x = np.mgrid[0:nz, 0:ny, 0:nx]
    if along_z:
        v = 0.2 + 0.8 * np.exp(-((z - 15.3) ** 2) / 40.0) * (x + 1) / nx
    else:
        v = 0.1 + 0.9 * (x + 2 * y) / (nx + 2 * ny) + 0 * z
    v = v.astype(np.float32)
    scene = {"interfero_scene": 1, "index_map": {"points": [[0.0, 0.0], [1.0, 0.05]]}}
    out = interfero.render(v, modes=["pcvr"], camera="+z", spacing=(0.5, 1.0, 1.0), scene=scene)
    opd = out["pcvr"]["opd"]
    assert opd.shape == (ny, nx)
    exact = np.array([[0.05 * exact_column_integral(v[:, j, i].astype(np.float64), 0.5) for i in range(nx)] for j in range(ny)])
    err = np.abs(opd - exact).max() / exact.max()
    # Float rounding: measured on lavapipe 6.8e-8 (constant along z) and 4.3e-8 (Gaussian) of the
    # largest OPD.
    assert err < 1e-6, err


def test_a_renderer_keeps_its_volume_between_calls_and_changes_parameters():
    r = interfero.Renderer(blob(), modes=["pcvr"], size=(32, 24))
    a = r.render(params={"pcvr": {"wavelength": 4.0, "phase_rad": 0.0}})
    b = r.render(params={"pcvr": {"wavelength": 8.0}})
    # The OPD does not depend on lambda; the image does.
    np.testing.assert_array_equal(a["pcvr"]["opd"], b["pcvr"]["opd"])
    assert np.abs(a["pcvr"]["rgba"] - b["pcvr"]["rgba"]).max() > 1e-3
    assert r.params["pcvr"]["wavelength"] == 8.0 and r.params["pcvr"]["phase_rad"] == 0.0
    # A turn of the orbit changes the image.
    c = r.render(camera={"azimuth_deg": 100, "elevation_deg": 10})
    assert np.abs(c["pcvr"]["opd"] - b["pcvr"]["opd"]).max() > 0


def test_a_pyramid_level_halves_every_axis_and_keeps_the_specimen():
    v = blob(nz=32, ny=32, nx=32)
    full = interfero.Renderer(v, modes=["pcvr"], camera="+z")
    coarse = interfero.Renderer(v, modes=["pcvr"], camera="+z", size=(32, 32), level=1)
    assert coarse.dims == (16, 16, 16)
    a, b = full.render()["pcvr"]["opd"], coarse.render()["pcvr"]["opd"]
    assert a.shape == b.shape == (32, 32)
    # The same box and the full resolution's statistics: the OPD moves by the coarser sampling only
    # (measured on lavapipe: RMS 0.97 % of the largest OPD for this smooth blob, largest 6.3 %).
    assert np.sqrt(np.mean((a - b) ** 2)) / a.max() < 0.02
    with pytest.raises(interfero.Error, match="level"):
        interfero.Renderer(v, modes=["pcvr"], level=-1)


def test_errors_are_interfero_errors_with_the_one_line_message(tmp_path):
    with pytest.raises(interfero.Error, match="no such file"):
        interfero.render(str(tmp_path / "missing.nrrd"))
    with pytest.raises(interfero.Error, match="3-D array"):
        interfero.render(np.zeros((4, 4), np.float32))
    with pytest.raises(interfero.Error, match="dtype"):
        interfero.render(np.zeros((4, 4, 4), np.complex64))
    with pytest.raises(interfero.Error, match="unknown mode 'nosuch'"):
        interfero.render(blob(), modes=["nosuch"])
    with pytest.raises(interfero.Error, match=r"\+q"):
        interfero.render(blob(), camera="+q")
    r = interfero.Renderer(blob(), modes=["pcvr"], size=(16, 12))
    with pytest.raises(interfero.Error, match="modulation"):
        r.render(params={"pcvr": {"modulation": 7}})
    with pytest.raises(interfero.Error, match="not one of this renderer's modes"):
        r.render(params={"dvr": {}})
    # (the renderer still works after a refused change)
    assert r.render()["pcvr"]["opd"].max() > 0
    assert isinstance(interfero.Error("x"), RuntimeError)


def test_scene_loads_edits_and_saves(tmp_path):
    sc = interfero.Scene({"interfero_scene": 1, "camera": {"view": "+z"}, "modes": {"pcvr": {"wavelength": 6.0}}})
    p = tmp_path / "s.json"
    sc.save(p)
    again = interfero.Scene.load(p)
    assert again.data["modes"]["pcvr"]["wavelength"] == 6.0
    again.data["modes"]["pcvr"]["wavelength"] = 7.0
    out = interfero.render(blob(), scene=again)
    assert out["pcvr"]["params"]["wavelength"] == 7.0
    # A bad scene is refused, and nothing is written.
    bad = interfero.Scene({"interfero_scene": 1, "camera": {"fov_deg": 0}})
    with pytest.raises(interfero.Error, match="fov_deg"):
        bad.save(tmp_path / "bad.json")
    assert not os.path.exists(tmp_path / "bad.json")
