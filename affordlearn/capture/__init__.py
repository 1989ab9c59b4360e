"""Capture folders (SPEC section 3): discovery, validation and image I/O."""
