"""The HDC Diffusion Transformer exactly as docs/design.md ("DiT denoiser") defines it.

Module names are the tensor names of the .safetensors file, so ``model.state_dict()``
exports without renaming (see export.py). The network works in normalized space; the
normalization statistics travel with the weights as the buffers of ``model.norm``.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import torch
from torch import nn

PREDICTIONS = ("x0", "epsilon")


@dataclass
class DiTConfig:
    """The "model" object of hdc.config (same keys, same meaning)."""

    obs_dim: int = 71
    action_dim: int = 19
    obs_horizon: int = 4
    action_horizon: int = 4
    d_model: int = 256
    n_heads: int = 8
    n_enc_layers: int = 4
    n_dec_layers: int = 4
    ffn_dim: int = 1024
    prediction: str = "x0"

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "prediction":
                continue
            v = getattr(self, f.name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ValueError(f"model.{f.name} must be a positive integer, got {v!r}")
        if self.d_model % self.n_heads != 0:
            raise ValueError(f"model.d_model ({self.d_model}) must be divisible by n_heads ({self.n_heads})")
        if self.d_model % 2 != 0 or self.d_model < 4:
            raise ValueError(f"model.d_model must be even and >= 4 (sinusoidal embedding), got {self.d_model}")
        if self.prediction not in PREDICTIONS:
            raise ValueError(f"model.prediction must be one of {PREDICTIONS}, got {self.prediction!r}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "DiTConfig":
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names)
        missing = sorted(names - set(d))
        if unknown:
            raise ValueError(f"hdc.config model: unknown key(s) {unknown}")
        if missing:
            raise ValueError(f"hdc.config model: missing key(s) {missing}")
        return cls(**d)


def sinusoidal_embedding(levels: torch.Tensor, dim: int) -> torch.Tensor:
    """sinus(k) of docs/design.md: [sin(k f_0..f_{h-1}), cos(k f_0..f_{h-1})], f_j = exp(-ln(1e4) j/(h-1)).

    Evaluated in float64 and rounded to float32, so that the C++ runtime (which does the same)
    agrees to the last bit instead of to float32 rounding of the argument.
    """
    half = dim // 2
    j = torch.arange(half, dtype=torch.float64, device=levels.device)
    freqs = torch.exp(-math.log(10000.0) * j / (half - 1))
    args = levels.to(torch.float64)[..., None] * freqs
    return torch.cat([torch.sin(args), torch.cos(args)], dim=-1).to(torch.float32)


class Normalizer(nn.Module):
    """Per-dimension mean/std of observations and actions (buffers exported with the weights)."""

    def __init__(self, obs_dim: int, action_dim: int) -> None:
        super().__init__()
        self.register_buffer("obs_mean", torch.zeros(obs_dim))
        self.register_buffer("obs_std", torch.ones(obs_dim))
        self.register_buffer("act_mean", torch.zeros(action_dim))
        self.register_buffer("act_std", torch.ones(action_dim))

    def set(self, obs_mean, obs_std, act_mean, act_std) -> None:
        for name, v in (("obs_mean", obs_mean), ("obs_std", obs_std), ("act_mean", act_mean), ("act_std", act_std)):
            t = torch.as_tensor(v, dtype=torch.float32)
            buf = getattr(self, name)
            if t.shape != buf.shape:
                raise ValueError(f"norm.{name}: expected shape {tuple(buf.shape)}, got {tuple(t.shape)}")
            if not torch.isfinite(t).all():
                raise ValueError(f"norm.{name} has non-finite values")
            if name.endswith("std") and not (t > 0).all():
                raise ValueError(f"norm.{name} must be > 0")
            buf.copy_(t)

    def normalize_obs(self, obs: torch.Tensor) -> torch.Tensor:
        return (obs - self.obs_mean) / self.obs_std

    def normalize_frame(self, obs) -> torch.Tensor:
        """One raw observation frame (any array-like of obs_dim values) -> normalized [obs_dim];
        ValueError naming the size otherwise. The policies' step/reset input."""
        obs = torch.as_tensor(obs, dtype=torch.float32).reshape(-1)
        if obs.numel() != self.obs_mean.numel():
            raise ValueError(f"obs has {obs.numel()} values, expected obs_dim = {self.obs_mean.numel()}")
        return self.normalize_obs(obs)

    def normalize_act(self, act: torch.Tensor) -> torch.Tensor:
        return (act - self.act_mean) / self.act_std

    def denormalize_act(self, act_n: torch.Tensor) -> torch.Tensor:
        return act_n * self.act_std + self.act_mean


class DiT(nn.Module):
    """mem = enc(obs_emb(obs) + obs_pos_emb); x = act_emb(noisy) + act_pos_emb + time_mlp(sinus(k));
    x = causal decoder(x, mem); out = head(ln_f(x)). Pre-norm layers, exact GELU, no dropout."""

    def __init__(self, config: DiTConfig) -> None:
        super().__init__()
        self.config = config
        c = config
        d = c.d_model
        self.obs_emb = nn.Linear(c.obs_dim, d)
        self.obs_pos_emb = nn.Parameter(torch.zeros(c.obs_horizon, d))
        enc_layer = nn.TransformerEncoderLayer(d, c.n_heads, c.ffn_dim, dropout=0.0, activation="gelu",
                                               batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(enc_layer, c.n_enc_layers, enable_nested_tensor=False)
        self.enc_norm = nn.LayerNorm(d)
        self.act_emb = nn.Linear(c.action_dim, d)
        self.act_pos_emb = nn.Parameter(torch.zeros(c.action_horizon, d))
        self.time_mlp = nn.Sequential(nn.Linear(d, 4 * d), nn.Mish(), nn.Linear(4 * d, d))
        dec_layer = nn.TransformerDecoderLayer(d, c.n_heads, c.ffn_dim, dropout=0.0, activation="gelu",
                                               batch_first=True, norm_first=True)
        self.decoder = nn.TransformerDecoder(dec_layer, c.n_dec_layers)
        self.ln_f = nn.LayerNorm(d)
        self.head = nn.Linear(d, c.action_dim)
        self.norm = Normalizer(c.obs_dim, c.action_dim)
        # Causal mask: action i attends to actions j <= i.
        mask = torch.triu(torch.full((c.action_horizon, c.action_horizon), float("-inf")), diagonal=1)
        self.register_buffer("causal_mask", mask, persistent=False)
        nn.init.normal_(self.obs_pos_emb, std=0.02)
        nn.init.normal_(self.act_pos_emb, std=0.02)

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        """Encoder memory [B, T_o, d] from normalized observations [B, T_o, obs_dim]."""
        mem = self.obs_emb(obs) + self.obs_pos_emb
        return self.enc_norm(self.encoder(mem))

    def decode(self, mem: torch.Tensor, noisy: torch.Tensor, levels: torch.Tensor) -> torch.Tensor:
        x = self.act_emb(noisy) + self.act_pos_emb + self.time_mlp(sinusoidal_embedding(levels, self.config.d_model))
        x = self.decoder(x, mem, tgt_mask=self.causal_mask)
        return self.head(self.ln_f(x))

    def forward(self, obs: torch.Tensor, noisy: torch.Tensor, levels: torch.Tensor) -> torch.Tensor:
        """obs [B, T_o, obs_dim], noisy [B, T_a, action_dim], levels [B, T_a] (long) -> [B, T_a, action_dim].

        All in normalized space; the output is x̂_0 or ε̂ per config.prediction."""
        c = self.config
        if obs.shape[1:] != (c.obs_horizon, c.obs_dim):
            raise ValueError(f"obs: expected [B, {c.obs_horizon}, {c.obs_dim}], got {list(obs.shape)}")
        if noisy.shape[1:] != (c.action_horizon, c.action_dim):
            raise ValueError(f"noisy: expected [B, {c.action_horizon}, {c.action_dim}], got {list(noisy.shape)}")
        if levels.shape != noisy.shape[:2]:
            raise ValueError(f"levels: expected {list(noisy.shape[:2])}, got {list(levels.shape)}")
        return self.decode(self.encode(obs), noisy, levels)


def num_params(model: DiT) -> int:
    """Parameters as the runtime counts them (every exported tensor except the norm buffers)."""
    return sum(p.numel() for p in model.parameters())
