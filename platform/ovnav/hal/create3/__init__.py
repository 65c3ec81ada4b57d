"""The iRobot Create 3 over ROS 2: message mirrors, the DDS client and the rclpy alternative."""
