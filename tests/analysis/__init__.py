"""Tests of uvms_pin.analysis."""
