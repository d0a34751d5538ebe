"""Zarr v2 and OME-Zarr stores written by Debian's python3-zarr (2.13) in the test itself, read back by
Interfero's reader (interfero.read: the voxels as the renderer gets them) and compared value for
value. python3-zarr has no OME writer: the multiscales metadata is written here, as NGFF 0.4 says."""
import os
import re

import numcodecs
import numpy as np
import pytest
import zarr  # (python3-zarr is in ./interfero's packages: a machine without it fails here, not skips)
from numcodecs import GZip, Blosc, Zlib, Zstd

import interfero


def phantom(shape, dtype):
    """Values that tell every voxel apart, within the dtype's range."""
    n = int(np.prod(shape))
    v = (np.arange(n, dtype=np.float64) * 37.0) % 1000.0
    if np.dtype(dtype).kind == "i":
        v -= 500.0
    if np.dtype(dtype).kind == "f":
        v = v / 7.0 - 60.0
    return v.reshape(shape).astype(dtype)


def as_kept(a, kept_dtype):
    return np.asarray(a).astype(kept_dtype)


COMPRESSORS = {
    "blosc-lz4-shuffle": Blosc(cname="lz4", clevel=5, shuffle=Blosc.SHUFFLE),
    "blosc-zstd-bitshuffle": Blosc(cname="zstd", clevel=3, shuffle=Blosc.BITSHUFFLE),
    "blosc-zlib-noshuffle": Blosc(cname="zlib", clevel=4, shuffle=Blosc.NOSHUFFLE),
    "blosc-lz4hc": Blosc(cname="lz4hc", clevel=6),
    "blosc-blosclz": Blosc(cname="blosclz", clevel=5),
    "zstd": Zstd(level=3),
    "gzip": GZip(level=5),
    "zlib": Zlib(level=5),
    "none": None,
}


@pytest.mark.parametrize("name", sorted(COMPRESSORS))
def test_every_compressor_reads_back_value_for_value(tmp_path, name):
    # Chunks that do not divide the shape: the edge chunks are partly outside the array.
    data = phantom((9, 10, 11), "<u2")
    path = tmp_path / f"{name}.zarr"
    z = zarr.open_array(str(path), mode="w", shape=data.shape, chunks=(4, 3, 5), dtype=data.dtype,
                        compressor=COMPRESSORS[name])
    z[:] = data
    got = interfero.read(path)
    assert got["format"] == "Zarr"
    assert got["voxels"].dtype == np.uint16
    np.testing.assert_array_equal(got["voxels"], data)


@pytest.mark.parametrize("dtype", ["|u1", "|i1", "<u2", ">u2", "<i2", ">i4", "<u4", "<f4", ">f4", "<f8", "<i8", ">u8"])
@pytest.mark.parametrize("order", ["C", "F"])
def test_dtypes_and_orders(tmp_path, dtype, order):
    data = phantom((6, 7, 8), dtype)
    path = tmp_path / "a.zarr"
    z = zarr.open_array(str(path), mode="w", shape=data.shape, chunks=(4, 4, 3), dtype=data.dtype, order=order)
    z[:] = data
    got = interfero.read(path)["voxels"]
    kept = {"|u1": np.uint8, "<u2": np.uint16, ">u2": np.uint16}.get(dtype, np.float32)
    assert got.dtype == kept
    np.testing.assert_array_equal(got, as_kept(data, kept))


@pytest.mark.parametrize("separator", [".", "/"])
def test_both_separators_and_missing_chunks_are_the_fill_value(tmp_path, separator):
    path = tmp_path / "sparse.zarr"
    z = zarr.open_array(str(path), mode="w", shape=(8, 8, 8), chunks=(4, 4, 4), dtype="<f4", fill_value=7.5,
                        dimension_separator=separator, compressor=Blosc(cname="lz4"))
    block = phantom((4, 4, 4), "<f4")
    z[4:8, 0:4, 4:8] = block  # one chunk of eight written
    stored = [f for _, _, fs in os.walk(path) for f in fs if not f.startswith(".")]
    assert len(stored) == 1
    got = interfero.read(path)
    expect = np.full((8, 8, 8), 7.5, np.float32)
    expect[4:8, 0:4, 4:8] = block
    np.testing.assert_array_equal(got["voxels"], expect)
    assert any("1 chunks read, 7 missing" in n for n in got["notes"]), got["notes"]


def test_a_missing_chunk_with_a_null_fill_value_is_an_error(tmp_path):
    path = tmp_path / "nofill.zarr"
    z = zarr.open_array(str(path), mode="w", shape=(4, 4, 8), chunks=(4, 4, 4), dtype="<u2", fill_value=None)
    z[:, :, 0:4] = 1
    with pytest.raises(interfero.Error, match=r"nofill\.zarr: chunk 0\.0\.1 is missing and the fill value is null"):
        interfero.read(path)


def write_ome(path, levels, axes, scales, compressor):
    """An NGFF 0.4 image: datasets "0", "1", ... and the multiscales written by hand."""
    g = zarr.open_group(str(path), mode="w")
    for i, a in enumerate(levels):
        g.create_dataset(str(i), data=a, chunks=tuple(min(4, n) for n in a.shape), compressor=compressor,
                         dimension_separator="/")
    g.attrs["multiscales"] = [{
        "version": "0.4",
        "axes": axes,
        "datasets": [{"path": str(i), "coordinateTransformations": [{"type": "scale", "scale": s}]}
                     for i, s in enumerate(scales)],
    }]


def test_ome_multiscales_levels_time_channel_and_scale(tmp_path):
    full = phantom((3, 2, 8, 12, 16), "<u2")  # t, c, z, y, x
    levels = [full, full[:, :, ::2, ::2, ::2].copy(), full[:, :, ::4, ::4, ::4].copy()]
    axes = [{"name": "t", "type": "time"}, {"name": "c", "type": "channel"},
            {"name": "z", "type": "space", "unit": "micrometer"}, {"name": "y", "type": "space", "unit": "micrometer"},
            {"name": "x", "type": "space", "unit": "micrometer"}]
    scales = [[1, 1, 0.5 * 2 ** k, 0.25 * 2 ** k, 0.25 * 2 ** k] for k in range(3)]
    path = tmp_path / "image.ome.zarr"
    write_ome(path, levels, axes, scales, Blosc(cname="zstd", shuffle=Blosc.SHUFFLE))
    for level in range(3):
        for t, c in ((0, 0), (2, 1), (1, 0)):
            got = interfero.read(path, level=level, time=t, channel=c)
            assert got["format"] == "OME-Zarr"
            np.testing.assert_array_equal(got["voxels"], levels[level][t, c])
            assert got["spacing"] == pytest.approx(tuple(scales[level][2:]))
            assert got["unit"] == "um"
    with pytest.raises(interfero.Error, match="level 3: the store has levels 0 to 2"):
        interfero.read(path, level=3)
    with pytest.raises(interfero.Error, match="--time 3: the store has 3 time points"):
        interfero.read(path, time=3)
    with pytest.raises(interfero.Error, match="--channel 2: the store has 2 channels"):
        interfero.read(path, channel=2)
    # The store renders, at its coarser level too, with the spacing its metadata gives.
    out = interfero.render(str(path), modes=["pcvr"], size=(32, 24), level=1)
    assert out["pcvr"]["opd"].max() > 0 and out["pcvr"]["opd_unit"] == "um"


def test_broken_stores_are_one_error_naming_the_file(tmp_path):
    def store(name, **kw):
        path = tmp_path / name
        z = zarr.open_array(str(path), mode="w", shape=(4, 4, 4), chunks=(2, 2, 2), dtype="<u2", **kw)
        z[:] = 3
        return path

    def error(path, pattern):
        with pytest.raises(interfero.Error) as e:
            interfero.read(path)
        msg = str(e.value)
        assert "\n" not in msg and str(path.name) in msg, msg
        assert re.search(pattern, msg), msg

    p = store("truncated-meta.zarr")
    text = (p / ".zarray").read_text()
    (p / ".zarray").write_text(text[: len(text) // 2])
    error(p, r"\.zarray.*is not JSON")

    p = store("corrupt-blosc.zarr", compressor=Blosc(cname="lz4"))
    chunk = p / "0.0.0"
    chunk.write_bytes(chunk.read_bytes()[:-3])
    error(p, r"chunk 0\.0\.0 is not a whole blosc frame")

    p = store("garbled-zstd.zarr", compressor=Zstd())
    chunk = p / "1.1.1"
    b = bytearray(chunk.read_bytes())
    b[len(b) // 2:] = b"\xff" * (len(b) - len(b) // 2)
    chunk.write_bytes(bytes(b))
    error(p, r"chunk 1\.1\.1")

    p = store("lz4-alone.zarr", compressor=numcodecs.LZ4())
    error(p, r"compressor 'lz4' is not one Interfero decodes")

    p = store("delta.zarr", filters=[numcodecs.Delta(dtype="<u2")])
    error(p, r"filters .* are not supported")

    p = tmp_path / "bool.zarr"
    zarr.open_array(str(p), mode="w", shape=(2, 2, 2), dtype=bool)[:] = True
    error(p, r"dtype '\|b1' is not one Interfero reads")

    p = tmp_path / "bad-attrs.zarr"
    write_ome(p, [phantom((4, 4, 4), "<u2")], ["z", "y", "x"], [[1, 1, 1]], None)
    (p / ".zattrs").write_text('{"multiscales": [{"datasets": [{"path": "../../etc"}]}]}')
    error(p, r"dataset path '\.\./\.\./etc' leaves the store")
    (p / ".zattrs").write_text('{"multiscales": ')
    error(p, r"\.zattrs is not JSON")
