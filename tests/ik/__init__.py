"""Tests of uvms_pin.ik."""
