"""Dense target kinds end to end: scenarios, exact moments from anchor images, bad input."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from helpers import generic_pose

from legvs.cli import main as cli
from legvs.moments.curves import fourier_star
from legvs.moments.multipolygon import MultiPolygon
from legvs.moments.raster import RasterTarget, load_grey
from legvs.runs import build, execute
from legvs.scenario import spec as scenario
from legvs.targets import RegionTarget, TextureTarget

ROOT = Path(__file__).resolve().parents[2]
DENSE = ("region", "region_hole", "curve", "image_region", "texture")


@pytest.mark.parametrize("name", DENSE)
def test_shipped_dense_scenarios_converge_free_flying(name, tmp_path):
    """Every dense kind runs on the free-flying camera (exact moments) to the goal pose."""
    sc = scenario.load(
        ROOT / "scenarios" / f"{name}.yaml",
        ["backend=kinematic", "output.plots=false", f"output.directory={tmp_path / 'o'}"],
    )
    res = execute.execute(build.prepare(sc, name), tmp_path / "o")
    s = res.summary
    assert s["status"] == "converged", s["message"]
    assert s["final_translation_error_m"] < 1e-6 and s["final_rotation_error_deg"] < 1e-4


def image(tmp_path: Path) -> Path:
    grey = np.full((60, 80), 255, np.uint8)
    cv2.ellipse(grey, (35, 28), (22, 12), 20, 0, 360, 60, -1)
    cv2.rectangle(grey, (50, 35), (70, 50), 0, -1)
    path = tmp_path / "ink.png"
    cv2.imwrite(str(path), grey)
    return path


@pytest.mark.parametrize("kind", ["curve", "raster", "texture", "holes"])
def test_moments_from_anchor_images_equal_the_exact_moments(kind, rng, tmp_path):
    """The kinds' moments from the images of their anchors (plane homography) equal the
    shapes' own exact moments from the pose."""
    if kind == "curve":
        shape = fourier_star(0.1, [(3, 0.22, 0.0), (2, 0.12, 0.5)])
        target = RegionTarget.of(shape)
    elif kind == "holes":
        outer = [[-0.12, 0.1], [0.06, 0.1], [0.06, -0.02], [0.14, -0.02], [0.14, -0.12],
                 [-0.12, -0.12]]  # fmt: skip
        hole = [[-0.07, 0.05], [0.01, 0.05], [0.01, -0.06], [-0.07, -0.06]]
        shape = MultiPolygon.from_rings([(outer, [hole])])
        target = RegionTarget.of(shape)
    else:
        grey = load_grey(image(tmp_path))
        shape = (
            RasterTarget.binary(grey, 0.2) if kind == "raster" else RasterTarget.texture(grey, 0.2)
        )
        target = (RegionTarget if kind == "raster" else TextureTarget).of(shape)
    for _ in range(3):
        T_wc = generic_pose(rng, target.centroid())
        T_co = T_wc.inverse()
        p = target.points_3d @ T_co.rotation.T + T_co.translation
        xy = p[:, :2] / p[:, 2:]
        got = target.moments(xy, 5).m
        exact = shape.moments(T_co, 5).m
        assert np.allclose(got, exact, rtol=1e-9, atol=1e-12 * abs(exact[0, 0]))


def write(tmp_path: Path, target: dict) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({"backend": "mujoco", "target": target}))
    return path


@pytest.mark.parametrize(
    ("target", "key"),
    [
        ({"shape": "image", "kind": "region", "image": "missing.png"}, "target.image"),
        ({"shape": "image", "kind": "texture", "image": "white.png"}, "target.image"),
        ({"shape": "image", "kind": "region", "image": "bad.png"}, "target.image"),
        ({"shape": "image", "kind": "region"}, "target.image"),
        ({"shape": "ellipse", "kind": "points"}, "target.shape"),
        ({"shape": "custom", "kind": "region",
          "points": [[0, 0], [0.1, 0.1], [0.1, -0.05], [0, 0.1]]}, "target.points"),
        ({"shape": "custom", "kind": "region", "components": [
            {"outer": [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]],
             "holes": [[[0.05, 0.05], [0.2, 0.05], [0.2, 0.2]]]}]}, "target.components[0]"),
        ({"shape": "image", "kind": "region", "image": "ink.png", "width": 2.0}, "desired"),
    ],
)  # fmt: skip
def test_bad_dense_targets_exit_2_naming_file_and_key(tmp_path, capsys, target, key):
    cv2.imwrite(str(tmp_path / "white.png"), np.full((20, 20), 255, np.uint8))
    (tmp_path / "bad.png").write_bytes(b"not a png")
    image(tmp_path)
    path = write(tmp_path, target)
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"legvs: {path}: {key}") and err.count("\n") == 1, err


def test_image_paths_are_relative_to_the_scenario_file():
    sc = scenario.load(ROOT / "scenarios" / "image_region.yaml")
    assert Path(sc.target.image) == ROOT / "scenarios" / "images" / "letter.png"


@pytest.mark.parametrize("name", ["region", "texture"])
def test_target_texel_sets_the_printed_texels(name):
    from legvs.runs.build import prepare

    fine, coarse = (
        prepare(scenario.load(ROOT / "scenarios" / f"{name}.yaml", [f"target.texel={t}"])).target
        for t in (2.5e-4, 1e-3)
    )
    assert (fine.texel, coarse.texel) == (2.5e-4, 1e-3)
    # the print's size stays; its texels (polygons: exactly the key, images: at most it) grow
    assert np.allclose(fine.texture.size, coarse.texture.size, atol=2e-3)
    assert coarse.texture.darkness.shape[1] < fine.texture.darkness.shape[1] / 2


def test_a_dense_target_is_printed_on_a_textured_plate():
    from legvs.sim.gl import use_gl

    use_gl()
    import mujoco

    from legvs.sim.models import T_WO_DEFAULT, TargetModel
    from legvs.sim.scene import _add_target

    spec = mujoco.MjSpec()
    target = RegionTarget([[-0.1, 0.1], [0.1, 0.05], [0.0, -0.1]])
    _add_target(spec, TargetModel(target, T_WO_DEFAULT))
    model = spec.compile()
    assert model.ntex == 1 and model.geom("target_quad").id >= 0
    plate = model.geom("plate")
    assert (
        model.mat_emission[plate.matid[0]] == model.mat_emission[model.geom("target_quad").matid[0]]
    )
