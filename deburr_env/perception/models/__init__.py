"""Neural networks of the perception stages (small, CPU-sized)."""

from deburr_env._lazy import lazy_exports

__all__ = [
    "PatchDiscriminator",
    "UNet",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "PatchDiscriminator": "unet",
    "UNet": "unet",
})
