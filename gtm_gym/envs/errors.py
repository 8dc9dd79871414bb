"""The environments' argument errors (one module, so every env module can raise them without
importing the configuration code that imports them back)."""

from __future__ import annotations


class ConfigError(ValueError):
    """An environment argument that is unknown, of the wrong type or out of range."""


class UnknownArgumentError(ConfigError, TypeError):
    """An unknown environment argument: a :class:`ConfigError` and also a ``TypeError``, as
    Python raises for an unexpected keyword, so wrappers that probe arguments (TorchRL's
    ``GymEnv`` passes ``frameskip`` and falls back on ``TypeError``) work."""
