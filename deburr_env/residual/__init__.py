"""Residual agents: the safe on-disk format (safetensors + JSON manifest), its loader, the privileged ceiling."""

from deburr_env._lazy import lazy_exports

__all__ = [
    "OracleCorrection",
    "SafeAgent",
    "convert_sb3_zip",
    "load_agent",
    "save_agent",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "OracleCorrection": "oracle_correction",
    "SafeAgent": "safe_agent",
    "convert_sb3_zip": "safe_agent",
    "load_agent": "safe_agent",
    "save_agent": "safe_agent",
})
