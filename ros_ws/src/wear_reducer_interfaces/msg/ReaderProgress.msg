# Flow control of the twin: what one reader of sim_node's streams is ready for and has
# taken. sim_node starts integrating when every reader it waits for is ready, and never
# runs more than its max_in_flight messages per topic ahead of any of them
# (back-pressure instead of loss; docs/twin.md).

std_msgs/Header header           # stamp: wall-clock time of the report; frame_id unused
string node                      # no unit; the reader's fully qualified node name
uint64 instance                  # [1] random id of this reader process (a restarted reader is a new instance)
bool ready                       # no unit; all its subscriptions and publishers of the run are matched
string[] topics                  # no unit; the topics counted in `received`
uint64[] received                # [1] messages taken per topic since this instance started
uint64[] last_sequence           # [1] publication sequence number of the last message taken per topic (0: unknown)
