"""The observation layout as Python reads it (hdc_training.observation_layout, from the JSON the
C++ library writes; the ctest "observation: layout JSON is the library's" keeps the file equal to
include/hdc/observation.h's table): the H1's known sizes and offsets, and its readers."""
import json

import numpy as np
import pytest

from hdc_training import dataset, export_run, observation_layout as L
from hdc_training.synthetic import synthetic_shards, write_dataset

J = 19


def test_the_h1_sizes_of_docs_design():
    assert L.state_dim(J) == 44
    assert L.goal_dim(3) == 27 and L.goal_dim(23) == 207
    assert L.obs_dim(J, 3) == 71 and L.obs_dim(J, 23) == 251
    assert L.obs_dim(J, 23, ("latency", "prev_action")) == 271
    assert L.optional_dims(("latency",), J) == 1 and L.optional_dims(("prev_action",), J) == J
    assert L.goal_bodies(251, J) == 23 and L.goal_bodies(90, J, ("prev_action",)) == 3
    with pytest.raises(ValueError, match="cannot hold"):
        L.goal_bodies(75, J)  # not 44 + 9·J
    with pytest.raises(ValueError, match="imu"):
        L.obs_dim(J, 3, ("imu",))


def test_offsets_are_the_terms_back_to_back_in_order():
    off = L.offsets(J, 3, ("latency", "prev_action"))
    assert list(off) == ["dof_pos", "dof_vel", "ang_vel", "gravity", "goal_pos_diff", "goal_ref_pos",
                         "goal_ref_vel", "latency", "prev_action"]
    assert off["dof_vel"] == (19, 19) and off["gravity"] == (41, 3) and off["goal_ref_pos"] == (53, 9)
    assert off["latency"] == (71, 1) and off["prev_action"] == (72, 19)
    assert "latency" not in L.offsets(J, 3)
    assert L.OPTIONAL_TERMS == dataset.EXTRA_TERMS == ("latency", "prev_action")


def test_the_json_is_the_only_source():
    raw = json.loads(L.PATH.read_text())
    assert [t["name"] for t in raw["terms"]] == [t["name"] for t in L.TERMS]
    assert all(t["noise"] is None or t["noise"] in raw["noise_scales"] for t in raw["terms"])
    assert all(t["optional"] == (t["block"] == "extra") for t in raw["terms"])
    assert L.noise_scales(J, 3)[:J] == [0.01] * J and L.noise_scales(J, 3, ("latency",))[-1] == 0.0


def test_export_checks_obs_dim_with_the_layout():
    block = export_run.observation_block(export_run.DEFAULT_ROBOT, "full", 271, J, ("latency", "prev_action"))
    assert block["observation"]["latency"] is True and block["observation"]["prev_action"] is True
    with pytest.raises(Exception, match="obs_dim 251, the model has 250"):
        export_run.observation_block(export_run.DEFAULT_ROBOT, "full", 250, J)


def test_dataset_appends_the_optional_terms_in_layout_order(tmp_path):
    shards = synthetic_shards(episodes=3, frames=20, shards=1, seed=1)
    s = shards[0]
    s["latency_s"] = np.array([0.01, 0.02, 0.03])
    s["executed_action"] = np.random.default_rng(0).normal(size=s["action"].shape).astype(np.float32)
    root = write_dataset(tmp_path / "d", shards)
    ds = dataset.HdcDataset(root, "3point", terms=("latency", "prev_action"))
    assert ds.obs_dim == 91
    rows = ds.shards[0].obs_rows(np.arange(ds.shards[0].frames))
    off = L.offsets(J, 3, ds.terms)
    lat0, _ = off["latency"]
    pa0, n = off["prev_action"]
    ends = s["episode_ends"]
    starts = np.concatenate([[0], ends[:-1]])
    assert np.allclose(rows[starts, lat0], [0.01, 0.02, 0.03])
    assert np.array_equal(rows[starts, pa0:pa0 + n], rows[starts, :J])  # q at an episode's start
    assert np.array_equal(rows[starts[0] + 1, pa0:pa0 + n], s["executed_action"][starts[0]])
