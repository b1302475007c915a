"""Gaits for planar quadrupeds: trot and more."""
