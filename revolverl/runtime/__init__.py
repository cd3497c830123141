"""What runs around the library: the registry type (and, as it moves here, backends, journal, tracking)."""

from revolverl.runtime.registry import Registry

__all__ = ["Registry"]
