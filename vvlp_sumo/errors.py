"""User-facing errors: the CLI prints them as one line, never a traceback."""


class VvlpError(Exception):
    """A problem with user input (file, field, name or value) that the user can fix."""


class ConfigError(VvlpError):
    """A configuration key, type or value is not acceptable; the message names the key."""
