"""The single-step MLP baseline (docs/design.md, "Baselines"): the past T_o observations → the next action.

The paper's Table 2b baseline: two hidden layers of 512 with ReLU and dropout 0.1, trained with
MSE on the normalized next action. Module names are the tensor names of the .safetensors file
(``layers.{i}.weight`` / ``.bias``, i = 0 … n_layers; the last one is the output layer), and the
normalization statistics travel with the weights as the buffers of ``norm``, as for the DiT.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import torch
import torch.nn.functional as F
from torch import nn

from .model import Normalizer


@dataclass
class MLPConfig:
    """The "model" object of an MLP file's hdc.config ("kind": "mlp"; same keys, same meaning)."""

    obs_dim: int = 71
    action_dim: int = 19
    obs_horizon: int = 4
    hidden_dim: int = 512
    n_layers: int = 2      # hidden layers
    dropout: float = 0.1   # training only; the runtime ignores it
    kind: str = "mlp"

    def __post_init__(self) -> None:
        if self.kind != "mlp":
            raise ValueError(f"model.kind must be 'mlp' for an MLPConfig, got {self.kind!r}")
        for name in ("obs_dim", "action_dim", "obs_horizon", "hidden_dim", "n_layers"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ValueError(f"model.{name} must be a positive integer, got {v!r}")
        if not (isinstance(self.dropout, (int, float)) and 0.0 <= self.dropout < 1.0):
            raise ValueError(f"model.dropout must be in [0, 1), got {self.dropout!r}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "MLPConfig":
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names)
        missing = sorted(names - set(d) - {"dropout"})
        if unknown:
            raise ValueError(f"hdc.config model: unknown key(s) {unknown}")
        if missing:
            raise ValueError(f"hdc.config model: missing key(s) {missing}")
        return cls(**d)


class MLP(nn.Module):
    """a = layers[L](h_L), h_{i+1} = dropout(relu(layers[i](h_i))), h_0 = the normalized history
    [T_o · obs_dim] flattened oldest first. Works in normalized space (norm.* as the DiT's)."""

    def __init__(self, config: MLPConfig) -> None:
        super().__init__()
        self.config = config
        c = config
        dims = [c.obs_horizon * c.obs_dim] + [c.hidden_dim] * c.n_layers + [c.action_dim]
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(dims[:-1], dims[1:]))
        self.norm = Normalizer(c.obs_dim, c.action_dim)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """obs [B, T_o, obs_dim] (normalized) -> the next action [B, action_dim] (normalized)."""
        c = self.config
        if obs.shape[1:] != (c.obs_horizon, c.obs_dim):
            raise ValueError(f"obs: expected [B, {c.obs_horizon}, {c.obs_dim}], got {list(obs.shape)}")
        h = obs.reshape(obs.shape[0], -1)
        for layer in self.layers[:-1]:
            h = F.dropout(F.relu(layer(h)), c.dropout, self.training)
        return self.layers[-1](h)


class MLPPolicy:
    """Streaming use of an MLP, as hdc::Controller runs it: reset fills the history with the
    first observation; step appends one raw observation and returns the raw next action."""

    def __init__(self, model: MLP) -> None:
        self.model = model.eval()
        self.history: torch.Tensor | None = None

    def _normalize(self, obs) -> torch.Tensor:
        return self.model.norm.normalize_frame(obs)

    def reset(self, obs) -> None:
        self.history = self._normalize(obs).expand(self.model.config.obs_horizon, -1).clone()

    @torch.no_grad()
    def step(self, obs) -> torch.Tensor:
        if self.history is None:
            raise RuntimeError("step() before reset()")
        self.history = torch.cat([self.history[1:], self._normalize(obs)[None]])
        return self.model.norm.denormalize_act(self.model(self.history[None])[0])


def num_params(model: MLP) -> int:
    return sum(p.numel() for p in model.parameters())
