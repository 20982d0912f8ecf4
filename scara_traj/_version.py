"""The package's version, read once from its installed metadata (``pyproject.toml`` is the one
place it is written)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__: str = version("scara-traj")
except PackageNotFoundError:  # a source tree that is not installed
    __version__ = "unknown"

__all__ = ["__version__"]
