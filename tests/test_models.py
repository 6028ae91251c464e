"""Model folders are complete, and every scene.xml steps cleanly under random commands
(after mujoco_menagerie's model_dir_test and model_test)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from swarm_mj.robots import OBJECTS, ROBOTS, models_dir, robot_type

FOLDERS = sorted(p.name for p in models_dir().iterdir() if p.is_dir() and not p.name.startswith("_"))


def test_registered_models_have_folders():
    assert set(ROBOTS.values()) | set(OBJECTS.values()) <= set(FOLDERS)


@pytest.mark.parametrize("folder", FOLDERS)
def test_model_folder_has_its_files(folder):
    d = models_dir() / folder
    for name in (f"{folder}.xml", "scene.xml", "README.md", "CHANGELOG.md"):
        assert (d / name).is_file(), f"models/{folder} lacks {name}"
    rows = _dimension_table((d / "README.md").read_text())
    assert len(rows) >= 3, f"models/{folder}/README.md needs its dimension table (part | value | unit | source)"
    for row in rows:
        assert row["value"] and row["source"], f"models/{folder}/README.md: {row['part']!r} lacks a value or source"


def _dimension_table(text: str) -> list[dict[str, str]]:
    """The rows of the first markdown table whose header has the columns part, value, source."""
    lines = [ln.strip() for ln in text.splitlines()]
    for i, line in enumerate(lines):
        cells = [c.strip().lower() for c in line.strip("|").split("|")]
        if line.startswith("|") and {"part", "value", "source"} <= set(cells):
            rows = []
            for body in lines[i + 2 :]:
                if not body.startswith("|"):
                    break
                rows.append(dict(zip(cells, (c.strip() for c in body.strip("|").split("|")), strict=False)))
            return rows
    return []


@pytest.mark.parametrize("folder", FOLDERS)
def test_scene_steps_without_warnings(folder):
    model = mujoco.MjModel.from_xml_path(str(models_dir() / folder / "scene.xml"))
    model.flg_surfacevel = 1
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    tracks = [i for i in range(model.ngeom) if model.geom(i).name.startswith(("track_", "wheel_"))]
    vmax = robot_type(folder).max_speed if folder in ROBOTS else 0.0
    steps_per_command = round(0.1 / model.opt.timestep)
    for _ in range(100):  # 10 s
        if tracks:
            left, right = rng.uniform(-vmax, vmax, 2)
            for i in tracks:
                model.geom_surfacevel[i, 2] = left if model.geom(i).name.endswith("_left") else right
        mujoco.mj_step(model, data, steps_per_command)
    assert all(w.number == 0 for w in data.warning), [
        (mujoco.mjtWarning(i).name, w.number) for i, w in enumerate(data.warning) if w.number
    ]
    assert np.all(np.isfinite(data.qpos))
    if folder in ROBOTS:
        assert abs(data.qpos[2]) < 0.01, "the robot left the floor"
