"""rosbag2-compatible MCAP bags without ROS: schemas, writer, reader, recover."""
