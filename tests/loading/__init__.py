"""Tests of uvms_pin.loading."""
