"""Teammate estimation for OLFO (seed 000 §2): Kalman filters fed only by received reports."""
