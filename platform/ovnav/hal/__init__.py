"""The hardware abstraction layer: one robot contract, three backends, safety, and the run loop.

``contract`` (Robot / Camera / LidarSource, ``BACKENDS``), ``config`` (the robot config file),
``safety`` (limits, watchdog, hazard back-off, signals), backends ``sim_robot``, ``real_robot``
(``create3`` over DDS or rclpy, ``zedx``, ``livox``) and ``replay_robot``, ``motion`` (discrete
actions closed loop on odometry), ``policies``, ``loop``, ``lidar_map``; the commands ``run_cli``
(``platform run``), ``replay_cli`` (``platform replay``) and ``bench_hal`` (``platform bench hal``).
``fakes`` holds the far side of the wire (a DDS Create 3, a MID-360 sender) for tests and the bench.
"""
