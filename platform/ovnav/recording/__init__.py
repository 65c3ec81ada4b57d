"""MCAP recording of robot runs with Foxglove schemas (``writer``) and a truncation-tolerant ``reader``."""
