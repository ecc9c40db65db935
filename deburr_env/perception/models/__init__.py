"""Neural networks of the perception stages (small, CPU-sized)."""

from deburr_env.perception.models.unet import PatchDiscriminator, UNet

__all__ = ["PatchDiscriminator", "UNet"]
