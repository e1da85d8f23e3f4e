// Robot models (URDF -> KDL).
