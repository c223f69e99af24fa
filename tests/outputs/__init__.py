"""Tests of uvms_pin.outputs."""
