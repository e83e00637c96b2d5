"""The committed test models are what hdc_training.fixtures writes (no hand-edited fixtures)."""
import json
import os

import torch

from hdc_training import safetensors_io
from hdc_training.fixtures import SETS, write_fixture

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "data")


def test_h1_tiny_model_regenerates_bit_identically(tmp_path):
    spec = SETS["h1"][0]
    write_fixture(spec, str(tmp_path))
    name = spec["name"] + ".safetensors"
    with open(tmp_path / name, "rb") as a, open(os.path.join(DATA, name), "rb") as b:
        assert a.read() == b.read(), f"tests/data/{name} is stale: python3 -m hdc_training.fixtures --set h1"
    assert not (tmp_path / (spec["name"] + ".cases.safetensors")).exists()
    tensors, meta = safetensors_io.load(str(tmp_path / name))
    cfg = json.loads(meta["hdc.config"])
    assert cfg["model"]["obs_dim"] == 71 and cfg["model"]["action_dim"] == 19
    assert cfg["observation"]["goal"] == "3point" and cfg["observation"]["bodies"] == ["left_hand", "right_hand", "head"]
    assert len(cfg["observation"]["joints"]) == 19 and cfg["robot"] == "unitree_h1" and cfg["control_hz"] == 50
    home = tensors["norm.act_mean"]  # float32: actions centred on the home pose
    assert home[2] == home[7] == torch.tensor(-0.4) and home[3] == home[8] == torch.tensor(0.8)
