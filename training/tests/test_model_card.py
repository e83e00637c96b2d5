"""The model card's dataset table: every dataset a run read, once, from its manifest."""
import json

import pytest

from hdc_training.model_card import _collect_row, _run_summary, figure_lines

COLLECT = {"episodes_kept": 2391, "episodes_fallen": 455, "frames": 1314040,
           "dr_ranges": {"enabled": True, "latency_s": [0.0, 0.09], "mass_scale": [0.7, 1.3],
                         "friction": [0.6, 1.2], "gain_scale": [0.75, 1.25]},
           "settings": {"stage": "pretrain", "motions": ["a.csv", "b.csv"], "action_noise_max_rad": 0.1,
                        "action_noise_tau_s": 0.3, "obs_noise_level": 0.0, "pushes": False, "seed": 17}}


def _run(root, name, data):
    run = root / name
    run.mkdir()
    (run / "config.json").write_text(json.dumps({"data": data}))
    (run / "metrics.jsonl").write_text(json.dumps({"step": 10, "wall_s": 3.0, "val_loss": 0.5}) + "\n")
    return run


def test_relative_data_paths_resolve_against_the_training_folder(tmp_path, monkeypatch):
    (tmp_path / "data" / "ou").mkdir(parents=True)
    (tmp_path / "data" / "ou" / "manifest.json").write_text(json.dumps({"collect": COLLECT}))
    (tmp_path / "training").mkdir()
    run = _run(tmp_path, "r1", ["../data/ou", "../data/missing"])
    monkeypatch.chdir(tmp_path)
    s = _run_summary(run, tmp_path / "training")
    assert list(s["manifests"]) == ["../data/ou"]  # the missing folder has no manifest: no row, no error
    assert s["data"] == "data/ou + data/missing"  # shown from where the card is written
    assert not _run_summary(run, tmp_path)["manifests"]  # resolved against the wrong folder: nothing


def test_collect_row_says_what_the_data_was():
    row = _collect_row("data/pretrain7ou", COLLECT)
    assert row.startswith("| `data/pretrain7ou` | pretrain | 2 | 2391 (455 fell) | 1314040 | ≤ 0.1 rad, OU τ 0.3 s |")
    assert "latency 0–0.09 s" in row and "| none | 17 |" in row
    white = {**COLLECT, "settings": {**COLLECT["settings"], "action_noise_tau_s": 0.0}}
    assert "≤ 0.1 rad, white" in _collect_row("d", white)


def test_collect_row_names_the_acting_policy():
    st = {**COLLECT["settings"], "action_noise_max_rad": 0.0, "executor": "h1-3point.safetensors"}
    assert "| none; `h1-3point.safetensors` acting |" in _collect_row("d", {**COLLECT, "settings": st})
    half = {**st, "executor_mix": 0.5}
    assert "| none; `h1-3point.safetensors` acting at 0.5 |" in _collect_row("d", {**COLLECT, "settings": half})


def test_figures_link_relative_to_the_card(tmp_path):
    (tmp_path / "docs" / "figures").mkdir(parents=True)
    png = tmp_path / "docs" / "figures" / "t.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n")
    lines = figure_lines([f"made by X={png}"], tmp_path / "docs" / "models" / "m.md")
    assert lines[:3] == ["## Tracking", "", "![t](../figures/t.png)"]
    assert "made by X" in lines[4]
    assert figure_lines([], tmp_path / "m.md") == []
    with pytest.raises(ValueError, match="CAPTION=FILE.png"):
        figure_lines([str(png)], tmp_path / "m.md")
    with pytest.raises(ValueError, match="no file"):
        figure_lines([f"c={tmp_path / 'missing.png'}"], tmp_path / "m.md")
