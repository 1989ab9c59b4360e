"""Geometry of one capture: back-projection, table plane, object cluster, shape descriptors."""
