"""Errors a user can cause. The CLI prints them as one line and exits with code 2."""


class FFGymError(Exception):
    """Base class: bad input, named precisely enough to fix without a traceback."""


class ConfigError(FFGymError, ValueError):
    """An unknown name, an inconsistent rate, a field that does not exist."""


class TaskError(FFGymError, ValueError):
    """A path that cannot be executed: unreachable, singular, beyond joint limits."""


class ResultsError(FFGymError):
    """A results file that is corrupt, truncated or of another schema."""
