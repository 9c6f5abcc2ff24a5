"""Errors a user can cause. The CLI prints them as one line and exits with code 2."""


class FFGymError(Exception):
    """Base class: bad input, named precisely enough to fix without a traceback."""


class ConfigError(FFGymError, ValueError):
    """An unknown name, an inconsistent rate, a field that does not exist."""


class TaskError(FFGymError, ValueError):
    """A path that cannot be executed: unreachable, singular, beyond joint limits."""


class ResultsError(FFGymError):
    """A results file that is corrupt, truncated or of another schema."""


def apart(value: float, limit: float, digits: int = 2, kind: str = "f") -> tuple[str, str]:
    """``value`` and ``limit`` formatted (``{:.<digits><kind>}``) with as many more digits as
    it takes for them to read differently, so that a message never says "0.63 ... (limit 0.63)"
    of a value just over its limit (the magnitudes are compared: -2.0001 is over a limit 2)."""
    for d in range(digits, digits + 12):
        if f"{abs(value):.{d}{kind}}" != f"{abs(limit):.{d}{kind}}":
            return f"{value:.{d}{kind}}", f"{limit:.{d}{kind}}"
    return f"{value:.{digits}{kind}}", f"{limit:.{digits}{kind}}"
