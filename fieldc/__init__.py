"""fieldc: a safety-field compiler for laser scanners beside planar machine arms."""

__version__ = "0.1.0"
