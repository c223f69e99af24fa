"""Tests of uvms_pin.campaign."""
