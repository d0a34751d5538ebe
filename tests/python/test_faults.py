"""Issue 31's Python faults: one Renderer shared by threads (items 9), numbers beyond the device's
float arithmetic (10) and camera values (11) refused with the command line's one-line message."""
import re
import threading

import numpy as np
import pytest

import interfero


def blob(nz=24, ny=20, nx=28):
    z, y, x = np.mgrid[0:nz, 0:ny, 0:nx]
    return np.exp(-((x - nx / 2) ** 2 + (y - ny / 2) ** 2 + (z - nz / 2) ** 2) / 30.0).astype(np.float32)


def test_one_renderer_used_from_two_threads_gives_the_images_of_one_thread():
    # Before the renderer serialised its calls, two threads crashed inside lavapipe (5 runs of 6) or
    # hung in submit_and_wait. Every call names its whole camera and the parameters that vary, so
    # its image does not depend on which call ran before it.
    r = interfero.Renderer(blob(), modes=["dvr", "pcvr"], size=(40, 30))
    jobs = [({"azimuth_deg": 20.0 + 17 * k, "elevation_deg": 5.0 + 3 * k, "fov_deg": 30},
             {"pcvr": {"wavelength": 1.5 + 0.5 * k, "phase_rad": 0.2 * k}}) for k in range(12)]
    alone = [r.render(camera=c, params=p) for c, p in jobs]
    shared = [None] * len(jobs)
    failures = []
    start = threading.Barrier(2)

    def work(first):
        try:
            start.wait()
            for i in range(first, len(jobs), 2):
                shared[i] = r.render(camera=jobs[i][0], params=jobs[i][1])
                r.params  # (reads the modes another thread is replacing)
        except Exception as e:  # noqa: BLE001  (reported below, not lost in the thread)
            failures.append(repr(e))

    threads = [threading.Thread(target=work, args=(t,)) for t in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not failures
    for i, (a, b) in enumerate(zip(alone, shared)):
        for mode in ("dvr", "pcvr"):
            np.testing.assert_array_equal(b[mode]["rgba"], a[mode]["rgba"], err_msg=f"job {i} {mode}")
        np.testing.assert_array_equal(b["pcvr"]["opd"], a["pcvr"]["opd"], err_msg=f"job {i}")
        assert b["pcvr"]["params"] == a["pcvr"]["params"]


@pytest.mark.parametrize("params, message", [
    ({"wavelength": 1e39}, "$.modes.pcvr.wavelength: 1e+39 is out of range [1e-20, 1e+20] (length units)"),
    ({"wavelength": 1e-45}, "$.modes.pcvr.wavelength: 1e-45 is out of range [1e-20, 1e+20] (length units)"),
    ({"phase_rad": 1e39}, "$.modes.pcvr.phase_rad: 1e+39 is out of range [-1e+06, 1e+06] (rad)"),
])
def test_values_beyond_float_are_refused_naming_the_key_and_the_range(params, message):
    # Each rendered 75 % NaN pixels without a word.
    r = interfero.Renderer(blob(), modes=["pcvr"], size=(16, 12))
    before = r.render(params={"pcvr": {"wavelength": 3.0}})["pcvr"]["rgba"]
    with pytest.raises(interfero.Error, match="^" + re.escape(message) + "$"):
        r.render(params={"pcvr": params})
    # (refused, not half applied: the next frame is the one before)
    np.testing.assert_array_equal(r.render()["pcvr"]["rgba"], before)
    # The same value from a scene given to the constructor.
    with pytest.raises(interfero.Error, match="^" + re.escape(message) + "$"):
        interfero.Renderer(blob(), size=(16, 12), scene={"interfero_scene": 1, "modes": {"pcvr": params}})


@pytest.mark.parametrize("camera, message", [
    ({"fov_deg": 0}, "camera.fov_deg: 0 is out of range [0.01, "),
    ({"fov_deg": 170}, "camera.fov_deg: 170 is out of range [0.01, "),
    ({"fov_deg": -10}, "camera.fov_deg: -10 is out of range [0.01, "),
    ({"fov_deg": 1000}, "camera.fov_deg: 1000 is out of range [0.01, "),
    ({"projection": "ortho"}, "camera.projection: 'ortho' is neither \"perspective\" nor \"orthographic\""),
])
def test_camera_values_a_scene_file_refuses_are_refused_from_python(camera, message):
    # Each was taken from Python and gave a blank image; the scene file refused it.
    r = interfero.Renderer(blob(), modes=["dvr"], size=(16, 12))
    before = r.render(camera={"azimuth_deg": 30, "elevation_deg": 20})["dvr"]["rgba"]
    with pytest.raises(interfero.Error, match="^" + re.escape(message)) as from_dict:
        r.render(camera=camera)
    with pytest.raises(interfero.Error) as from_file:
        interfero.Renderer(blob(), modes=["dvr"], size=(16, 12), scene={"interfero_scene": 1, "camera": camera})
    # One check: the scene file's message is the dict's under the file's JSON path.
    assert str(from_file.value) == "$." + str(from_dict.value)
    # The camera is as it was.
    np.testing.assert_array_equal(r.render()["dvr"]["rgba"], before)
