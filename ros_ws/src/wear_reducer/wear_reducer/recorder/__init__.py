"""recorder/: the MCAP recorder (recorder_node's parts): the node, its managed wrapper,
configuration and parameters, the recording-profile gate, the MCAP writer.

Modules:

* ``config``       The recorder's configuration: what to record, where, how (validated once), and the topic ...
* ``managed``      The recorder as a managed (lifecycle) node: ``recorder_node``'s process
* ``mcap_sink``    MCAP files in the ROS 2 profile, split by size or duration (no ROS import: unit-testable)
* ``node``         The recorder node: raw subscriptions of the twin's topics (and any others) into MCAP files
* ``params``       The recorder's ROS parameters: every setting of :class:`RecorderConfig` declared read-only ...
* ``profile``      The recorder's side of the recording profile: raw CDR bytes of a subscription -> the ...
"""
