"""MAVLink mission transfer: the link, the upload/download/clear state machines, and a
benchmark (against the emulated vehicle of :mod:`uavplan.emulator`, or MAVSDK's server
through a lossy relay).

pymavlink chooses MAVLink 1 or 2 once, when it is first imported, from the ``MAVLINK20``
environment variable. The mission protocol needs MAVLink 2 (``mission_type`` is a MAVLink 2
extension), so this package sets the variable before any of its modules imports pymavlink.
Nothing here imports pymavlink itself: planning code that never talks to a vehicle does not
load it. :func:`uavplan.mavlink.link.mavlink_dialect` checks the choice took effect and
repairs it if pymavlink was imported earlier by someone else.
"""

import os

os.environ.setdefault("MAVLINK20", "1")
