# The Python module against the CLI: the same scene, seed and photons give the same image,
# and the same bad input the same message. ctest runs this with PYTHONPATH at build/python and
# PPMCL_BINARY naming build/ppmcl (tests/CMakeLists.txt). The import is not guarded: a module
# that cannot be imported fails the run instead of skipping it.
import json
import os
import subprocess
import sys

# On several PoCL threads photons win their compare-exchanges in a varying order, and so the
# float sums differ between runs; one thread makes two renders comparable value for value.
# Set before the first OpenCL call (PoCL reads it then), for this process and the CLI's.
os.environ["POCL_MAX_PTHREAD_COUNT"] = "1"

import numpy
import pytest

import ppmcl

WIDTH, HEIGHT = 32, 24


def glass_scene():
    return {
        "camera": {"eye": [0, 2.2, 6.5], "look_at": [0, 0.8, 0], "fov_y": 40, "width": WIDTH, "height": HEIGHT},
        "materials": {"floor": {"type": "diffuse", "albedo": [0.75, 0.75, 0.75]}, "glass": {"type": "glass"}},
        "shapes": [
            {"type": "sphere", "center": [0, 1, 0], "radius": 1, "material": "glass"},
            {"type": "quad", "corner": [-8, 0, -8], "edge1": [0, 0, 16], "edge2": [16, 0, 0], "material": "floor"},
        ],
        "lights": [{"type": "point", "position": [4, 6, 3], "intensity": [100, 100, 100]}],
        "render": {"photons": 20000, "batch": 5000},
    }


def cli(*arguments):
    binary = os.environ.get("PPMCL_BINARY")
    assert binary, "PPMCL_BINARY must name the ppmcl executable (ctest sets it)"
    return subprocess.run([binary, *arguments], capture_output=True, text=True, timeout=300)


def write_scene(directory, scene):
    path = directory / "scene.json"
    path.write_text(json.dumps(scene))
    return path


def test_devices_lists_the_cli_devices():
    devices = ppmcl.devices()
    assert len(devices) > 0
    listed = cli("devices")
    assert listed.returncode == 0, listed.stderr
    for device in devices:
        assert f"{device['index']}: {device['name']}\n" in listed.stdout
        assert device["compute_units"] > 0 and device["global_memory"] > 0


def test_snapshot_is_a_float32_image_of_the_camera_size():
    renderer = ppmcl.Renderer(ppmcl.Scene.from_dict(glass_scene()), photons=4000, seed=3)
    emitted = 0
    while not renderer.finished:
        step = renderer.step()
        assert step > 0
        emitted += step
    assert emitted == renderer.photons_emitted == 4000
    assert renderer.step() == 0
    image = renderer.snapshot()
    assert image.shape == (HEIGHT, WIDTH, 3)
    assert image.dtype == numpy.float32
    assert numpy.all(numpy.isfinite(image))
    assert numpy.all(image >= 0)
    assert image.max() > 0  # the lit floor
    stats = renderer.stats()
    assert stats["photons_emitted"] == 4000
    assert stats["batches"] >= 1 and stats["hit_points"] > 0
    assert stats["device"] == renderer.device["name"]


def test_step_takes_at_most_the_photons_asked():
    renderer = ppmcl.Renderer(ppmcl.Scene.from_dict(glass_scene()), photons=4000)
    assert renderer.step(300) == 300
    assert renderer.photons_emitted == 300


def test_same_seed_and_photons_give_the_cli_image(tmp_path):
    scene_path = write_scene(tmp_path, glass_scene())
    output = tmp_path / "cli.exr"
    rendered = cli("render", str(scene_path), "--photons", "12000", "--seed", "7", "-o", str(output), "--quiet")
    assert rendered.returncode == 0, rendered.stderr
    expected = ppmcl.read_image(str(output))

    renderer = ppmcl.Renderer(ppmcl.Scene.load(str(scene_path)), photons=12000, seed=7)
    assert renderer.run() == 12000
    image = renderer.snapshot()
    assert image.shape == expected.shape == (HEIGHT, WIDTH, 3)
    # The EXR holds the same float32 values: on one PoCL thread nothing but rounding could differ.
    numpy.testing.assert_allclose(image, expected, rtol=1e-6, atol=1e-12)

    # And the seed matters: another one gives another image (so the comparison above can fail).
    other = ppmcl.Renderer(ppmcl.Scene.load(str(scene_path)), photons=12000, seed=8)
    other.run()
    assert numpy.count_nonzero(other.snapshot() != expected) > expected.size // 100


def test_dict_and_file_give_the_same_scene(tmp_path):
    from_file = ppmcl.Renderer(ppmcl.Scene.load(str(write_scene(tmp_path, glass_scene()))), photons=3000)
    from_dict = ppmcl.Renderer(ppmcl.Scene.from_dict(glass_scene()), photons=3000)
    from_file.run()
    from_dict.run()
    numpy.testing.assert_array_equal(from_file.snapshot(), from_dict.snapshot())


# The CLI's last message, without its "ppmcl: " prefix (it may run over several lines).
def cli_message(result):
    assert result.returncode != 0
    start = result.stderr.rfind("ppmcl: ")
    assert start >= 0 and (start == 0 or result.stderr[start - 1] == "\n"), result.stderr
    return result.stderr[start + len("ppmcl: "):].rstrip("\n")


def test_a_bad_field_raises_the_cli_message(tmp_path):
    scene = glass_scene()
    scene["camera"]["width"] = -5
    path = write_scene(tmp_path, scene)
    message = cli_message(cli("render", str(path), "-o", str(tmp_path / "out.exr")))
    assert "camera.width" in message
    with pytest.raises(ppmcl.SceneError) as raised:
        ppmcl.Scene.load(str(path))
    assert str(raised.value) == message
    assert isinstance(raised.value, ValueError) and isinstance(raised.value, ppmcl.Error)
    # From a dict, the message names the dict's path in place of the file.
    with pytest.raises(ppmcl.SceneError) as raised:
        ppmcl.Scene.from_dict(scene, path=str(path))
    assert str(raised.value) == message


def test_a_missing_file_raises_the_cli_message(tmp_path):
    path = str(tmp_path / "absent.json")
    message = cli_message(cli("render", path, "-o", str(tmp_path / "out.exr")))
    with pytest.raises(ppmcl.SceneError) as raised:
        ppmcl.Scene.load(path)
    assert str(raised.value) == message
    assert path in message


def test_settings_are_checked_as_the_cli_checks_them():
    scene = ppmcl.Scene.from_dict(glass_scene())
    with pytest.raises(ppmcl.UsageError, match=r"^photons: expected an integer in \[1, 2\^50\], got 0$"):
        ppmcl.Renderer(scene, photons=0)
    with pytest.raises(ppmcl.UsageError, match=r"^alpha: expected a number in \(0, 1\), got 1.5$"):
        ppmcl.Renderer(scene, alpha=1.5)
    with pytest.raises(ppmcl.UsageError, match=r'^eye: expected "stochastic" or "fixed", got \'sideways\'$'):
        ppmcl.Renderer(scene, eye="sideways")
    with pytest.raises(ppmcl.UsageError, match=r"^seed: expected .*, got -1$"):
        ppmcl.Renderer(scene, seed=-1)
    with pytest.raises(ppmcl.UsageError, match=r"^photon: not a render setting; expected one of photons, "):
        ppmcl.Renderer(scene, photon=10)
    # Text as the command line takes it.
    assert ppmcl.Renderer(scene, photons="2k", eye="fixed").run() == 2000


def test_a_missing_device_raises_the_cli_message(tmp_path):
    path = write_scene(tmp_path, glass_scene())
    message = cli_message(cli("render", str(path), "--device", "no such device", "-o", str(tmp_path / "out.exr")))
    with pytest.raises(ppmcl.Error) as raised:
        ppmcl.Renderer(ppmcl.Scene.load(str(path)), device="no such device")
    assert str(raised.value).rstrip("\n") == message
    assert "the devices are:" in message


# An unusable PoCL cache costs only speed, as in the CLI: the same warning, then a render.
# In a fresh interpreter: the cache directories are prepared once per process.
def test_an_unusable_kernel_cache_warns_as_the_cli_does(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    environment = dict(os.environ, POCL_CACHE_DIR=str(blocker / "cache"))
    path = write_scene(tmp_path, glass_scene())
    rendered = subprocess.run([os.environ["PPMCL_BINARY"], "render", str(path), "--photons", "1000", "--quiet",
                               "-o", str(tmp_path / "out.exr")], capture_output=True, text=True, env=environment, timeout=300)
    assert rendered.returncode == 0, rendered.stderr
    warning = [line for line in rendered.stderr.splitlines() if "kernel cache" in line]
    assert len(warning) == 1 and str(blocker) in warning[0]
    script = ("import sys, ppmcl\n"
              "r = ppmcl.Renderer(ppmcl.Scene.load(sys.argv[1]), photons=1000)\n"
              "print(r.run())\n")
    module = subprocess.run([sys.executable, "-c", script, str(path)], capture_output=True, text=True,
                            env=environment, timeout=300)
    assert module.returncode == 0, module.stderr
    assert module.stdout.strip() == "1000"
    # The temporary directory's name differs per process.
    assert [line.split("; using")[0] for line in module.stderr.splitlines() if "kernel cache" in line] == \
           [warning[0].split("; using")[0]]


def test_aov_layers_are_arrays_of_the_camera_size():
    renderer = ppmcl.Renderer(ppmcl.Scene.from_dict(glass_scene()), photons=4000, aov="albedo,normal,depth")
    renderer.run()
    layers = renderer.aovs()
    assert sorted(layers) == ["albedo", "depth", "normal"]
    assert layers["albedo"].shape == (HEIGHT, WIDTH, 3) and layers["depth"].shape == (HEIGHT, WIDTH, 1)
    # The floor seen directly at the bottom row: its albedo, normal +y.
    assert numpy.allclose(layers["albedo"][-1, 0], [0.75, 0.75, 0.75], atol=1e-4)
    assert numpy.allclose(layers["normal"][-1, 0], [0, 1, 0], atol=1e-3)
    assert ppmcl.Renderer(ppmcl.Scene.from_dict(glass_scene()), photons=100).aovs() == {}
    with pytest.raises(ppmcl.UsageError, match='aov: expected albedo, normal or depth.*"shine"'):
        ppmcl.Renderer(ppmcl.Scene.from_dict(glass_scene()), aov="albedo,shine")


def test_halt_noise_stops_run_at_its_estimate():
    scene = glass_scene()
    del scene["render"]["photons"]  # halt_noise alone: no photon count stops it first
    renderer = ppmcl.Renderer(ppmcl.Scene.from_dict(scene), halt_noise=0.05)
    renderer.run()
    assert renderer.estimated_rel_mse is not None and renderer.estimated_rel_mse < 0.05
    assert renderer.photons_emitted < 2**40
    assert ppmcl.Renderer(ppmcl.Scene.from_dict(glass_scene()), photons=100).estimated_rel_mse is None
