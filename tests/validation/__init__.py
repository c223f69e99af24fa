"""Tests of uvms_pin.validation."""
