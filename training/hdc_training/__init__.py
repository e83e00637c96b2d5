"""libhdc training package: the PyTorch reference of the HDC denoiser (docs/design.md), its
noise schedule, the .safetensors exporter/loader and the streaming (Algorithm 1) loop."""

__all__ = ["model", "schedule", "export", "safetensors_io", "streaming", "fixtures"]
