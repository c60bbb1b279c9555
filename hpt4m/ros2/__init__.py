"""ROS 2 on the wire without a ROS installation: the ROS 2 messages as Cyclone DDS types (msgs), and the
participants, topic names and QoS that make a cyclonedds program an ordinary ROS 2 node to rmw_cyclonedds_cpp
(dds). Importing this package loads neither; cyclonedds is loaded by the module that needs it."""
