"""Python tooling for SPH_SLIP: analytic references, analysis of runs."""
__version__ = "0.1.0"
