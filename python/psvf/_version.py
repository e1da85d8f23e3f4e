"""The version of psvf: the one place it is written. CMakeLists.txt, the wheel's metadata
(pyproject.toml) and ``psvf.__version__`` read it from here."""
__version__ = "0.1.0"
