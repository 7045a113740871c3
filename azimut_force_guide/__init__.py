"""azimut_force_guide: move the AZIMUT-3 robot by pushing it (ROS 2 Jazzy, Python)."""

__all__ = ['__version__']

__version__ = '0.1.0'
