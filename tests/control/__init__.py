"""Tests of uvms_pin.control and its plugins."""
