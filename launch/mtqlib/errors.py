"""The one exception of the launcher."""


class LaunchError(Exception):
    """What ends the launcher: cli.main() prints `mtq: error: MSG` to stderr and
    exits with `code`. MSG None prints nothing (the tool that failed has said
    why: its code is the launcher's).

    Not a RuntimeError: the commands catch RuntimeError to take their cluster
    down, and this must pass through them as sys.exit did."""

    def __init__(self, msg, code=1):
        super().__init__(msg)
        self.msg = msg
        self.code = code
