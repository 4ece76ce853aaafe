"""Twin recordings (MCAP, ROS 2 profile): reading, decoding, the offline report and the player.

* :mod:`.fields`: the twin's message types and their fields as dicts of numpy arrays;
* :mod:`.decode`: the fast numpy CDR reader of the bulk message types (also used live);
* :mod:`.read`: reading files and folders of split files, loss accounting, TwinData;
* :mod:`.figures` and :mod:`.report`: the figures and report.md (``write_report``);
* :mod:`.play`: publishing a recording again (``--play``, needs rclpy);
* :mod:`.cli`: the ``replay`` command line.

The analyses behind the report that are not about files are in
:mod:`sim_core.analysis.windows` and :mod:`sim_core.analysis.spectrum`.
"""

PROG = "replay"  # the program name the command line's and the player's messages start with
