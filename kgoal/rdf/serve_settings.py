"""The endpoint's defaults, named once for the library and the command line (standard library
only, so that building `kgoal`'s parser stays instant)."""

PORT = 7879
TIME_LIMIT = 5.0  # seconds a query or an update may run
REQUEST_TIMEOUT = 5.0  # seconds a client has to send its whole request
WORKERS = 32  # requests served at once
BACKLOG = 256  # connections the kernel queues beyond those
