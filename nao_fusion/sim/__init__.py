"""Scene simulation with pybullet (DIRECT mode, CPU TinyRenderer) and camera models."""
