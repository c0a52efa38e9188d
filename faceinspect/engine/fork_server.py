"""The fork server's first import (``processes.PRELOAD``): from here on it dies with the process
that started it, even if that one is SIGKILLed, and so do the workers it forks.

multiprocessing starts the fork server with a command line of its own, and only lets it import
modules before it serves: this import is that hook, and the module's only use."""

from faceinspect.engine.processes import arm_fork_server

arm_fork_server()
