"""The HPT4M error hierarchy: one base class the CLI turns into a single red line."""


class HPT4MError(Exception):
    """Base of every error HPT4M raises on purpose (bad input, missing device, bad config)."""


class ConfigError(HPT4MError):
    """A YAML file or a parameter value is malformed, unknown or out of range."""


class SourceError(HPT4MError):
    """A frame source cannot be opened or read (missing path, unknown scheme, corrupt file, no device)."""


class FrameError(SourceError):
    """One frame is unusable (corrupt, mismatched sizes); readers skip it and go on."""


class SceneError(ConfigError):
    """A simulator scene file is malformed."""


class ModelError(HPT4MError):
    """A classifier model or its labels/model card is missing, corrupt or inconsistent."""


class DependencyError(HPT4MError):
    """An optional library (OpenNI2, torch) is not installed; the message says how to install it."""


class RunFolderError(HPT4MError):
    """A `process` run folder lacks a file a report or the metrics need, or holds one of an older format."""
