"""Tests of uvms_pin.compose."""
