"""Reading and writing run outputs."""

from .atomic import write_json_atomic, write_npz_atomic

__all__ = ["write_json_atomic", "write_npz_atomic"]
