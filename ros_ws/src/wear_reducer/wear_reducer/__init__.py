"""ROS 2 side of the wear-reducer digital twin (nodes hold no physics: that is sim_core)."""
