"""topotrack — plan and simulate line-following differential-drive robots on topological maps."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("topotrack")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"

__all__ = ["__version__"]
