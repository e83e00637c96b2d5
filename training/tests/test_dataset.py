"""Dataset format validation, windowing (padding, no window across an episode) and statistics."""
import json

import numpy as np
import pytest
import torch

from hdc_training.dataset import (DatasetError, HdcDataset, WindowDataset, compute_norm_stats,
                                  split_episodes)
from hdc_training.synthetic import synthetic_shards, write_dataset

T_O, T_A = 3, 4


def marked_shards():
    """Two shards; every value encodes (episode, frame in episode) so windows can be checked exactly.
    Episode lengths include one shorter than T_a (no window) and one exactly T_a (one window)."""
    lengths = [[7, 2, 10], [4, 9]]
    shards, ep = [], 0
    for lens in lengths:
        rows3, rowsf, acts, ends = [], [], [], []
        for n in lens:
            for f in range(n):
                code = 1000.0 * ep + f
                rows3.append(np.full(71, code)); rowsf.append(np.full(251, code))
                acts.append(np.full(19, code + 0.5))
            ends.append(sum(lens[:len(ends) + 1]))
            ep += 1
        shards.append({"obs_3point": np.array(rows3), "obs_full": np.array(rowsf), "action": np.array(acts),
                       "episode_ends": np.array(ends)})
    return shards, [n for lens in lengths for n in lens]


@pytest.fixture
def marked(tmp_path):
    shards, lengths = marked_shards()
    root = write_dataset(tmp_path / "d", shards)
    return HdcDataset(root, "3point"), lengths


def test_windows_pad_at_start_and_never_cross_episodes(marked):
    data, lengths = marked
    ws = WindowDataset(data, np.arange(data.num_episodes), T_O, T_A)
    assert len(ws) == sum(max(0, n - T_A + 1) for n in lengths)
    seen = set()
    for i in range(len(ws)):
        obs, act = ws[i]
        assert obs.shape == (T_O, 71) and act.shape == (T_A, 19)
        ep, t = divmod(int(act[0, 0].item() - 0.5), 1000)
        seen.add((ep, t))
        # actions: a_t .. a_{t+T_a-1} of the same episode
        assert torch.equal(act[:, 0], torch.tensor([1000.0 * ep + t + k + 0.5 for k in range(T_A)]))
        assert t + T_A <= lengths[ep]
        # observations: o_{t-T_o+1} .. o_t oldest first, the first frame repeated before the start
        want = [1000.0 * ep + max(0, t - (T_O - 1) + k) for k in range(T_O)]
        assert torch.equal(obs[:, 0], torch.tensor(want))
        assert torch.all(obs == obs[:, :1])  # whole rows, not mixed columns
    assert seen == {(e, t) for e, n in enumerate(lengths) for t in range(n - T_A + 1)}


def test_batch_indexing_matches_single(marked):
    data, _ = marked
    ws = WindowDataset(data, np.arange(data.num_episodes), T_O, T_A)
    idx = np.array([5, 0, len(ws) - 1, 3, 5])
    obs, act = ws[idx]
    for j, i in enumerate(idx):
        o, a = ws[int(i)]
        assert torch.equal(obs[j], o) and torch.equal(act[j], a)
    with pytest.raises(IndexError):
        ws[len(ws)]


def test_window_subset_of_episodes(marked):
    data, lengths = marked
    ws = WindowDataset(data, [1, 3], T_O, T_A)  # episode 1 is too short: only episode 3's windows
    assert len(ws) == lengths[3] - T_A + 1
    _, act = ws[np.arange(len(ws))]
    assert torch.all((act[:, 0, 0] - 0.5) // 1000 == 3)


def test_norm_stats_match_numpy_and_floor(tmp_path):
    shards = synthetic_shards(episodes=6, frames=40, shards=2, seed=1)
    shards[0]["obs_3point"][:, 5] = 2.0  # constant dimension in shard 0...
    shards[1]["obs_3point"][:, 5] = 2.0  # ...and shard 1
    data = HdcDataset(write_dataset(tmp_path / "d", shards), "3point")
    eps = [0, 2, 3]
    st = compute_norm_stats(data, eps, std_floor=0.01)
    rows = np.concatenate([data.shards[s].obs[a:b] for s, a, b in data.episodes()[eps]]).astype(np.float64)
    acts = np.concatenate([data.shards[s].action[a:b] for s, a, b in data.episodes()[eps]]).astype(np.float64)
    np.testing.assert_allclose(st.obs_mean, rows.mean(0), rtol=1e-5, atol=1e-5)
    want_std = np.maximum(rows.std(0), 0.01)
    np.testing.assert_allclose(st.obs_std, want_std, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(st.act_std, np.maximum(acts.std(0), 0.01), rtol=1e-4, atol=1e-6)
    assert st.obs_std[5] == pytest.approx(0.01)


def test_split_by_episode():
    tr, va = split_episodes(20, 0.1, seed=3)
    assert len(va) == 2 and len(tr) == 18 and set(tr).isdisjoint(va) and set(tr) | set(va) == set(range(20))
    tr2, va2 = split_episodes(20, 0.1, seed=3)
    assert np.array_equal(va, va2)
    assert len(split_episodes(3, 0.01, seed=0)[1]) == 1  # at least one held-out episode
    assert len(split_episodes(5, 0.0, seed=0)[1]) == 0


def _good(tmp_path):
    return write_dataset(tmp_path / "d", synthetic_shards(episodes=4, frames=20, shards=2))


def test_rejects_bad_manifest(tmp_path):
    root = _good(tmp_path)
    m = json.loads((root / "manifest.json").read_text())
    for patch, msg in [({"format": "v0"}, "format"), ({"stage": "x"}, "stage"), ({"action_dim": "19"}, "action_dim"),
                       ({"obs_dims": {"full": 251}}, "obs_dims.3point"), ({"shards": []}, "shards")]:
        (root / "manifest.json").write_text(json.dumps({**m, **patch}))
        with pytest.raises(DatasetError, match=msg):
            HdcDataset(root, "3point")
    (root / "manifest.json").write_text("{\n  bad")
    with pytest.raises(DatasetError, match="line 2"):
        HdcDataset(root, "3point")
    with pytest.raises(DatasetError, match="manifest.json: file missing"):
        HdcDataset(tmp_path / "nowhere", "3point")


def test_several_directories_read_as_one_dataset(tmp_path):
    shards, lengths = marked_shards()
    a = write_dataset(tmp_path / "a", shards[:1])
    b = write_dataset(tmp_path / "b", shards[1:])
    both = HdcDataset([a, b], "3point")
    one = HdcDataset(write_dataset(tmp_path / "one", shards), "3point")
    assert both.frames == one.frames and both.num_episodes == one.num_episodes == len(lengths)
    assert np.array_equal(both.episodes(), one.episodes())
    assert both.source == [str(a), str(b)] and one.source == str(tmp_path / "one")
    wa, wo = (WindowDataset(d, np.arange(d.num_episodes), T_O, T_A) for d in (both, one))
    assert len(wa) == len(wo)
    for i in range(len(wa)):
        assert all(torch.equal(x, y) for x, y in zip(wa[i], wo[i]))


def test_several_directories_must_agree(tmp_path):
    a = write_dataset(tmp_path / "a", synthetic_shards(episodes=2, frames=20, shards=1))
    b = write_dataset(tmp_path / "b", synthetic_shards(episodes=2, frames=20, shards=1), stage="posttrain")
    with pytest.raises(DatasetError, match=r"b/manifest.json: field \"stage\" is 'posttrain' but .*a/manifest.json"):
        HdcDataset([a, b], "3point")
    mixed = HdcDataset([a, b], "3point", mixed_stages=True)  # allowed when asked for: the first's stage
    assert mixed.stage == "pretrain" and mixed.num_episodes == 4
    assert HdcDataset([b, a], "3point", mixed_stages=True).stage == "posttrain"
    c = write_dataset(tmp_path / "c", synthetic_shards(episodes=2, frames=20, shards=1), control_hz=100)
    with pytest.raises(DatasetError, match="control_hz"):
        HdcDataset([a, c], "3point")
    with pytest.raises(DatasetError, match="control_hz"):  # the other fields still must agree
        HdcDataset([a, c], "3point", mixed_stages=True)
    with pytest.raises(DatasetError, match="nowhere/manifest.json: file missing"):
        HdcDataset([a, tmp_path / "nowhere"], "3point")
    with pytest.raises(DatasetError, match="no dataset directory"):
        HdcDataset([], "3point")


@pytest.mark.parametrize("fname,value,msg", [
    ("obs_3point.npy", np.zeros((10, 70), np.float32), r"obs_3point.npy: shape \[10, 70\], expected"),
    ("action.npy", np.zeros((10, 19), np.float64), "action.npy: dtype float64"),
    ("episode_ends.npy", np.array([3, 3], np.int64), "strictly increasing"),
    ("episode_ends.npy", np.array([3, 9], np.int64), "last episode ends at 9"),
])
def test_rejects_bad_arrays(tmp_path, fname, value, msg):
    root = _good(tmp_path)
    m = json.loads((root / "manifest.json").read_text())
    m["shards"][0].update(frames=10, episodes=2)
    (root / "manifest.json").write_text(json.dumps(m))
    good = synthetic_shards(episodes=2, frames=5, shards=1)[0]
    for k in ("obs_3point", "obs_full", "action"):
        np.save(root / "shard-00000" / f"{k}.npy", good[k])
    np.save(root / "shard-00000" / "episode_ends.npy", good["episode_ends"])
    HdcDataset(root, "3point")  # consistent before the corruption
    np.save(root / "shard-00000" / fname, value)
    with pytest.raises(DatasetError, match=msg):
        HdcDataset(root, "3point")


def test_rejects_nonfinite_and_missing_files(tmp_path):
    root = _good(tmp_path)
    a = np.load(root / "shard-00001" / "action.npy")
    a[7, 4] = np.nan
    np.save(root / "shard-00001" / "action.npy", a)
    with pytest.raises(DatasetError, match=r"shard-00001/action.npy: non-finite value at row 7, column 4"):
        HdcDataset(root, "3point")
    HdcDataset(root, "3point", check_finite=False)
    (root / "shard-00000" / "obs_full.npy").unlink()
    HdcDataset(root, "3point", check_finite=False)  # the other goal's file is not needed
    with pytest.raises(DatasetError, match="obs_full.npy: file missing"):
        HdcDataset(root, "full", check_finite=False)


def test_latency_term_is_each_episodes_latency(tmp_path):
    shards, lengths = marked_shards()
    lat = [[0.01, 0.02, 0.03], [0.0, 0.09]]
    for s, l in zip(shards, lat):
        s["latency_s"] = l
    root = write_dataset(tmp_path / "d", shards)
    plain, data = HdcDataset(root, "full"), HdcDataset(root, "full", terms=("latency",))
    assert (plain.obs_dim, data.obs_dim) == (251, 252)
    ws = WindowDataset(data, np.arange(data.num_episodes), T_O, T_A)
    flat = [v for l in lat for v in l]
    for i in range(0, len(ws), 3):
        obs, act = ws[i]
        ep = int(act[0, 0].item() - 0.5) // 1000
        assert obs.shape == (T_O, 252)
        assert torch.all(obs[:, :251] == obs[:, :1])  # the recorded columns are untouched
        assert torch.allclose(obs[:, 251], torch.tensor(flat[ep], dtype=torch.float32))
    stats = compute_norm_stats(data, np.arange(data.num_episodes), 1e-3)
    frames = np.repeat(flat, lengths)
    assert stats.obs_mean.shape == (252,) and np.isclose(stats.obs_mean[251], frames.mean(), atol=1e-6)
    assert np.isclose(stats.obs_std[251], frames.std(), atol=1e-6)


def test_latency_term_errors_name_the_file(tmp_path):
    shards, _ = marked_shards()
    root = write_dataset(tmp_path / "none", shards)  # no episodes.json
    with pytest.raises(DatasetError, match=r"shard-00000/episodes.json: file missing"):
        HdcDataset(root, "3point", terms=("latency",))
    shards[0]["latency_s"], shards[1]["latency_s"] = [0.01, 0.02], [0.0, 0.09]  # shard 0 has 3 episodes
    root = write_dataset(tmp_path / "short", shards)
    with pytest.raises(DatasetError, match=r"shard-00000/episodes.json: 2 kept episodes, episode_ends.npy has 3"):
        HdcDataset(root, "3point", terms=("latency",))
    shards[0]["latency_s"] = [0.01, -0.02, 0.03]
    root = write_dataset(tmp_path / "neg", shards)
    with pytest.raises(DatasetError, match=r"episodes\[1\].dr.latency_s must be a number >= 0"):
        HdcDataset(root, "3point", terms=("latency",))
    # Dropped episodes (hdc-collect --drop-fallen) are listed but hold no rows: skipped.
    shards[0]["latency_s"] = [0.01, 0.02, 0.03]
    root = write_dataset(tmp_path / "dropped", shards)
    p = root / "shard-00000" / "episodes.json"
    d = json.loads(p.read_text())
    d["episodes"].insert(1, {"episode": 9, "dropped": True, "dr": {"latency_s": 0.5}})
    p.write_text(json.dumps(d))
    data = HdcDataset(root, "3point", terms=("latency",))
    assert float(data.shards[0].latency[7]) == pytest.approx(0.02)  # episode 1 starts at row 7


def test_prev_action_term_is_the_previous_executed_target_or_the_first_q(tmp_path):
    shards, lengths = marked_shards()
    for s in shards:
        s["latency_s"] = [0.04] * len(s["episode_ends"])
    root = write_dataset(tmp_path / "none", shards)
    with pytest.raises(DatasetError, match="shard-00000/executed_action.npy: file missing"):
        HdcDataset(root, "3point", terms=("prev_action",))
    for s in shards:
        s["executed_action"] = s["action"] + 0.25  # label + "noise"
    root = write_dataset(tmp_path / "d", shards)
    data = HdcDataset(root, "3point", terms=("latency", "prev_action"))
    assert data.obs_dim == 71 + 1 + 19
    s = data.shards[0]
    rows = s.obs_rows(np.arange(s.frames))
    # Shard 0 holds episodes of 7, 2 and 10 frames; obs = 1000·episode + frame, label = that + 0.5.
    starts = {0, 7, 9}
    for r in range(s.frames):
        want = s.obs[r, 0] if r in starts else s.action[r - 1, 0] + 0.25
        assert rows[r, 72] == want and np.all(rows[r, 72:] == rows[r, 72])
        assert rows[r, 71] == np.float32(0.04) and np.array_equal(rows[r, :71], s.obs[r])
    with pytest.raises(DatasetError, match="in that order"):
        HdcDataset(root, "3point", terms=("prev_action", "latency"))
    with pytest.raises(DatasetError, match="subset"):
        HdcDataset(root, "3point", terms=("past",))
