"""The server's defaults, in one place and without imports: ``ServerConfig`` takes them, and
``serve --help`` states them (it is built before anything slow is imported)."""

DEFAULT_HOST = "127.0.0.1"  # loopback; the original binds 0.0.0.0 (§9.1)
SYNC_ANSWER_TIMEOUT_MS = 1000.0  # > a 200 ms planning pause, well below pClient's 2 s time-out
SYNC_SILENCE_S = 2.0  # sync mode stops waiting for a robot silent this long: pClient's own time-out
GRACE_S = 1.0  # served after the run has finished, before exiting
AUTOSTART_ROBOTS = 1
DEFAULT_WEB_PORT = 8000  # the browser viewer's: ``serve --web`` and ``ciberrato-gym view --port``
