"""Faithful fakes of the hardware on the other side of the wire (used by tests and ``platform bench hal``).

They speak the real protocols on loopback: a Cyclone DDS Create 3 participant and a Livox MID-360
UDP sender. They are never used by the product's own code paths.
"""
