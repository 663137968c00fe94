"""auvid: identify an AUV's 6-DOF motion model from manoeuvring tests and plan/follow routes with it.

Import cost matters: `auvid --help` must stay fast, so this package root imports nothing heavy.
"""

__version__ = "0.1.0"
