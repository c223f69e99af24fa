"""Tests of uvms_pin.sim."""
