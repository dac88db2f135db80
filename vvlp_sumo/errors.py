"""User-facing errors: the CLI prints them as one line, never a traceback."""


class VvlpError(Exception):
    """A problem with user input (file, field, name or value) that the user can fix."""


class ConfigError(VvlpError):
    """A configuration key, type or value is not acceptable; the message names the key."""


def interrupted(exc: BaseException | None) -> bool:
    """Whether ``exc`` is a Ctrl-C or SIGTERM (a KeyboardInterrupt), also where a library raised
    another error from it: numba turns one that arrives while it loads a compiled kernel into a
    SystemError whose cause is the KeyboardInterrupt."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False
