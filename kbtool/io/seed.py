"""Seeds of kbtool's random choices: whole numbers 0 .. 2**32 - 1, checked, never masked.

Every seeded command and task takes its seed through :func:`check_seed`, so a
negative seed or one of 2**32 or more is a located error, not an internal one,
and two different seeds never give the same run (a seed is never reduced
modulo 2**32).
"""

from __future__ import annotations

import operator

from kbtool.errors import KbError, UsageError

#: The largest seed accepted (seeds are 32-bit, as NumPy's legacy seeding).
MAX_SEED = 2**32 - 1


def check_seed(seed: object, *, key: str = "seed", error: type[KbError] = UsageError) -> int:
    """``seed`` as an int if it is a whole number in 0 .. :data:`MAX_SEED`.

    Raises:
        UsageError: (or ``error``) not an integer (a bool or a float is not
            one), negative, or over :data:`MAX_SEED`; ``key`` names it.
    """
    try:
        value = operator.index(seed)  # type: ignore[arg-type]
    except TypeError:
        value = None
    if value is None or isinstance(seed, bool) or not 0 <= value <= MAX_SEED:
        raise error(
            f"{key} must be a whole number from 0 to {MAX_SEED}, got {str(seed)[:40]}",
            key=key,
            code="bad-seed",
            expected=f"0 .. {MAX_SEED}",
            hint="any seed in that range gives its own reproducible run",
        )
    return value


__all__ = ["MAX_SEED", "check_seed"]
