# Default parameters of recorder_node (ROS 2 parameter file; pass with
#   recorder_node --ros-args --params-file config/recorder.yaml).
# Command-line flags (recorder_node --help) set the same parameters.
# Keyed by /** (any namespace, any node name), so it applies to a renamed or namespaced node too.
/**:
  ros__parameters:
    output: "logs/recording"      # output folder; files <folder>/<name>_<i>.mcap
    topics: [""]                  # extra topics (string array), "/name" or "/name:pkg/msg/Type"; [""] = none
                                  # (a params file has no typed empty list: [] is rejected, [""] means empty)
    twin: true                    # record every topic of the twin (wear_reducer.messages.topics.TWIN_TOPICS)
    all_topics: false             # also record every other topic that appears
    max_bytes: 0                  # split when a file reaches this size [B]; 0 = never; else [65536, 1099511627776]
    max_duration: 0.0             # split after this many seconds of recording [s]; 0 = never; else [1, 1e7]
    chunk_size: 1048576           # uncompressed chunk size [B], [1024, 67108864]
    compression: "zstd"           # zstd | lz4 | none
    flush_interval: 1.0           # finish the open chunk at least this often [s], [0.01, 3600]
    qos_depth: 1000               # subscription history depth [1, 100000]
    discovery_period: 0.5         # how often new publishers/topics are looked for [s], [0.05, 60]
    rosbag2_metadata: true        # write metadata.yaml (rosbag2 layout) beside the .mcap files
    diagnostics_period: 1.0       # period of the recorder's /diagnostics [s] (wall clock); 0 = off, else [0.05, 60]
    profile: "full"               # recording profile: full (every message) | events (state and mesh forces at full
                                  # rate around events, decimated between; times in simulated seconds)
    decimation: 10                # events: keep 1 message in this many of state and mesh forces between events, [1, 1e6]
    pre_trigger_s: 0.2            # events: full rate this long before each event [s simulated], [0, 60]
    post_trigger_s: 0.5           # events: full rate this long after each event [s simulated], [0, 600]
    event_latency_s: 20.0         # events: how late (simulated) an event may arrive and still reach back [s], [0, 600]
    torque_band_nm: 1.0           # events: a motor-torque reversal crosses from above +band to below -band [N m], [0, 1e6]
    force_band_n: 100.0           # events: a reversal of a batch's mean sun-planet force across the band [N], [0, 1e9]
    use_sim_time: false           # true: log_time from /clock (as rosbag2 --use-sim-time); nothing before the first /clock
    autostart: true               # false: unconfigured until ~/change_state configures and activates it (a managed node)
