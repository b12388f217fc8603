"""Bad input for a scene: exit 2, one line naming the file and the key."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from legvs.cli import main as cli

ROOT = Path(__file__).resolve().parents[2]


def scene_file(tmp_path: Path, image: np.ndarray, **target) -> Path:
    cv2.imwrite(str(tmp_path / "poster.png"), image)
    data = {
        "backend": "kinematic",
        "camera": {"resolution": [160, 120]},
        "target": {"shape": "image", "kind": "scene", "image": "poster.png", "width": 1.2} | target,
        "start": {"translation": [0.01, 0.0, -0.02]},
        "features": {"set": "legendre"},
        "control": {"max_iterations": 300},
    }
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def textured() -> np.ndarray:
    v, u = np.mgrid[0:300, 0:400]
    return (128 + 60 * np.sin(u / 9.0) * np.cos(v / 13.0)).astype(np.uint8)


@pytest.mark.parametrize(
    ("image", "target", "key", "fragment"),
    [
        (np.full((300, 400), 200, np.uint8), {}, "target.image", "texture"),
        (textured(), {"width": 0.3}, "target.width", "covers the camera's view"),
        (textured(), {"weight": {"inset": 80}}, "target.weight.inset", "no pixel"),
        (textured(), {"weight": {"band": 0}}, "target.weight.band", "(0, 1]"),
        (textured(), {"kind": "scene", "shape": "square"}, "target.shape", "image for kind"),
    ],
)
def test_bad_scene_exits_2_naming_the_key(tmp_path, capsys, image, target, key, fragment):
    path = scene_file(tmp_path, image, **target)
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {key}" in err and fragment in err and "Traceback" not in err, err
    assert err.count("\n") == 1


def test_a_scene_set_needs_a_scene(tmp_path, capsys):
    path = tmp_path / "quad.yaml"
    path.write_text(yaml.safe_dump({"backend": "kinematic", "features": {"set": "photometric"}}))
    assert cli.main(["validate", str(path)]) == 2
    assert "features.set" in capsys.readouterr().err


def test_lighting_is_for_scenes(tmp_path, capsys):
    path = tmp_path / "quad.yaml"
    path.write_text(yaml.safe_dump({"backend": "kinematic", "noise": {"lighting": [1.2, 0]}}))
    assert cli.main(["validate", str(path)]) == 2
    assert "noise.lighting" in capsys.readouterr().err


def test_a_textured_scene_converges_on_the_free_flying_camera(tmp_path):
    """A small start: the weighted-moment set servoes the warped frames to the goal."""
    from legvs.runs.build import prepare
    from legvs.runs.execute import simulate
    from legvs.scenario.spec import load

    path = scene_file(tmp_path, textured())
    tr = simulate(prepare(load(path), str(path)))
    assert tr.status == "converged", tr.message
    # stopped at its measured floor: a fraction of a millimetre
    assert tr.translation_error[-1] < 5e-4 and tr.rotation_error[-1] < 0.05
