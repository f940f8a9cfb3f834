"""Nopython kernels: the joint law, the exact stepper, the period map and its fixed point.

Nothing here knows about models, YAML or files: plain floats and arrays in, arrays out.
"""
