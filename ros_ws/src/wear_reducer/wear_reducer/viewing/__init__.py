"""viewing/: the Rerun side: the logger of the twin's entities (live and from MCAP), the
timeline, the motion-map and readers' parts, and ``wear-reducer view``.

Modules:

* ``logger``      What the twin logs to Rerun, live or from a recording: :class:`TwinRerunLogger` (the ...
* ``motion``      What the Rerun sink logs of the live motion classes (issue #14, item 5), kept apart from ...
* ``readers``     What the Rerun sink logs of the sensors' readers (issue #15), kept apart from ...
* ``timeline``    The one Rerun timeline of the twin: simulation time, as a duration in ns
* ``view``        Serve a run's Rerun recording to the web viewer, on loopback only
"""
