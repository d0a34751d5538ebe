"""Interfero from Python: phase-contrast (PCVR) and DIC (DICVR) renders of numpy volumes.

    import numpy as np, interfero
    vol = np.load("cell.npy")                      # indexed [z, y, x], as mrcfile, tifffile, napari
    out = interfero.render(vol, modes=["dvr", "pcvr"], size=(320, 240), camera="+z",
                           spacing=(2.0, 1.0, 1.0), params={"pcvr": {"wavelength": 8.0}})
    out["pcvr"]["rgba"]      # (240, 320, 4) float32, linear
    out["pcvr"]["opd"]       # (240, 320): the optical path difference, in the volume's length unit

A Renderer keeps the device and the volume between calls (a loop over wavelengths or angles does not
upload again); a Scene loads, edits and saves scene JSON. Every error is an interfero.Error with the
same one-line message the command line prints.
"""
import json as _json
import os as _os
import tempfile as _tempfile

from . import _paths

# The modes and shaders this package was built or installed with (unless the environment says).
_os.environ.setdefault("INTERFERO_PLUGIN_PATH", _paths.MODES)
_os.environ.setdefault("INTERFERO_SHADER_DIR", _paths.SHADERS)

from . import _native  # noqa: E402  (after the paths: the engine reads them)
from ._native import Error  # noqa: E402,F401

__all__ = ["render", "read", "Renderer", "Scene", "Error", "set_log_level"]

set_log_level = _native.set_log_level
set_log_level("warn")

_AXES = ("+x", "-x", "+y", "-y", "+z", "-z")


def _camera_json(camera):
    if camera is None:
        return ""
    if isinstance(camera, str):
        if camera not in _AXES:
            raise Error(f"camera: '{camera}' is not a view (+x -x +y -y +z -z) nor an orbit dict")
        return _json.dumps({"view": camera})
    if isinstance(camera, dict):
        known = {"azimuth_deg", "elevation_deg", "fov_deg", "projection"}
        unknown = set(camera) - known
        if unknown:
            raise Error(f"camera: unknown key(s) {sorted(unknown)}; an orbit takes {sorted(known)}")
        return _json.dumps(camera)
    raise Error("camera: a view ('+z', ...) or an orbit dict {'azimuth_deg': ..., 'elevation_deg': ...}")


class Scene:
    """A scene file's JSON: load, edit (the `data` dict), save. Checked by the engine when saved or
    rendered, so a bad key or value is one interfero.Error naming its JSON path."""

    def __init__(self, data=None):
        self.data = dict(data) if data else {"interfero_scene": 1}

    @classmethod
    def load(cls, path):
        try:
            with open(path) as f:
                return cls(_json.load(f))
        except OSError as e:
            raise Error(f"{path}: cannot open the scene file ({e.strerror})") from None
        except ValueError as e:
            raise Error(f"{path}: not JSON ({e})") from None

    def to_json(self):
        return _json.dumps(self.data, indent=2)

    def save(self, path):
        # (checked first: a scene the engine refuses is not written)
        Renderer._check_scene(self.to_json())
        # (as the engine writes every file: a temporary of its own beside the target, created
        # exclusively, flushed to disk, renamed over it; a failure leaves the old file and no temporary)
        folder = _os.path.dirname(_os.path.abspath(path))
        fd, tmp = _tempfile.mkstemp(prefix=_os.path.basename(path) + ".", suffix=".part", dir=folder)
        try:
            _os.fchmod(fd, 0o644)  # (mkstemp's 0600 would hide a scene from its other readers)
            with _os.fdopen(fd, "w") as f:
                f.write(self.to_json() + "\n")
                f.flush()
                _os.fsync(f.fileno())
            _os.replace(tmp, path)
        except BaseException:
            try:
                _os.unlink(tmp)
            except OSError:
                pass
            raise


class Renderer:
    """One session: the device, the modes and the volume, kept between render() calls.

    volume: a 3-D numpy array indexed [z, y, x] (uint8, uint16, float32 used in place when
    C-contiguous; other integer dtypes, float16 and float64 converted to float32), or a path to any file the
    command line reads; None takes the scene's volume (or the bundled cell).
    spacing: (z, y, x) voxel size in `unit` (default 1 voxel each).
    modes: mode names (default: the scene's, or dvr); size: (width, height) in pixels.
    scene: a Scene, a dict, or a path to a scene file (its volume, camera, modes, optics).
    level: a coarser level of the volume's pyramid (each halves every axis; a large file's levels are
    built once into the decode cache), 0 full resolution."""

    def __init__(self, volume=None, modes=None, size=None, camera=None, spacing=None, unit="", scene=None,
                 level=0, validate=False):
        scene_json = ""
        if isinstance(scene, (str, _os.PathLike)):
            scene = Scene.load(scene)
        if isinstance(scene, dict):
            scene = Scene(scene)
        if scene is not None:
            scene_json = scene.to_json()
        path = ""
        array = None
        if isinstance(volume, (str, _os.PathLike)):
            path = _os.fspath(volume)
        elif volume is not None:
            array = volume
        view = camera if isinstance(camera, str) else ""
        if view and view not in _AXES:
            raise Error(f"camera: '{view}' is not a view (+x -x +y -y +z -z) nor an orbit dict")
        self._native = _native.Renderer(scene_json, path, array, list(spacing or []), unit, list(modes or []),
                                        list(size or []), view, level, validate)
        self._camera = camera if isinstance(camera, dict) else None

    @staticmethod
    def _check_scene(text):
        # A tiny session would be costly; the engine's own parser runs in a renderer's construction,
        # so a scene is checked by opening it without a volume read: the bundled phantom at size 8.
        data = _json.loads(text)
        probe = dict(data)
        probe["volume"] = {"phantom": "ramp", "size": 8}
        _native.Renderer(_json.dumps(probe), "", None, [], "", [], [8, 8], "", 0, False)

    @property
    def params(self):
        """Each mode's parameters as they are now, {mode: {key: value}}."""
        return _json.loads(self._native.params_json())

    @property
    def dims(self):
        """The volume's shape, (z, y, x)."""
        return tuple(self._native.dims())

    def render(self, camera=None, params=None):
        """One frame of every mode: {mode: {"rgba": (h, w, 4) float32, "opd"/"dopd"/"wavelength": (h, w)
        where the mode makes them, "<channel>_unit": str, "scalars": {...}, "params": {...}}}.
        camera: a view ("+z", ...) or an orbit dict; params: {mode: {key: value}}, kept for later calls."""
        cam = camera if camera is not None else self._camera
        self._camera = None
        out = self._native.render(_camera_json(cam), _json.dumps(params) if params else "")
        for m in out.values():
            m["params"] = _json.loads(m.pop("params_json") or "{}")
        return out


def render(volume=None, modes=None, size=None, camera=None, spacing=None, params=None, unit="", scene=None, level=0):
    """Render `volume` once (see Renderer): {mode: {"rgba", "opd", ...}}."""
    r = Renderer(volume, modes=modes, size=size, camera=camera, spacing=spacing, unit=unit, scene=scene, level=level)
    return r.render(params=params)


def read(path, level=0, time=0, channel=-1):
    """Read a volume file or store with Interfero's own readers, as the renderer sees it.

    Returns {"voxels": array [z, y, x] (uint8, uint16 or float32, the type the engine keeps),
    "spacing": (z, y, x), "unit", "format", "notes"}. `level` is an OME-Zarr store's multiscales level
    (0 the finest); `time` and `channel` choose along a t or c axis (a multi-channel file of another
    format needs `channel`)."""
    return _native.read(_os.fspath(path), int(level), int(time), int(channel))
