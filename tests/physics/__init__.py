"""Tests of uvms_pin.physics, against the mathematics."""
