"""Tests of uvms_pin.model."""
