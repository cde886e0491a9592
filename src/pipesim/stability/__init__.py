"""Stability of steady screw motion: MuJoCo's own linearisation and an independent model."""
