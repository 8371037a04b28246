"""Shared by every test directory: Ctrl-C works whatever started the test run.

A process started in the background by a non-interactive shell inherits SIGINT as
ignored, and Python then installs no KeyboardInterrupt handler; the interrupt tests
(and the command-line runs they start, which inherit the disposition) would see nothing.
Restoring Python's default handler here also gives the children the default action.
"""

import signal

if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
