"""Context-dependent sEMG recognition for multifunctional bionic hand prostheses."""

__version__ = "0.1.0"
